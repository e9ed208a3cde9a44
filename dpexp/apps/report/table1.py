"""Table 1 of Hu, Du & Krstic (2019) from run files, beside the paper's values: CSV, Markdown and LaTeX.

The table reads the metrics stored as attributes of ``/metrics`` in each ``run.h5`` (integrated by the
engine at every RK4 step, not from the decimated log); it never recomputes them. "Mean deviation" is
not defined in the paper: Table 1 here uses mean |e| over the whole run (``mean_abs_*``); Table 1b gives
mean |e| after the settling time (``mean_abs_*_settled``) beside the same paper values.
"""

from __future__ import annotations

import csv
import math
import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dpexp.apps.report.cases import CASES

# The paper's Table 1 (Hu, Du & Krstic 2019, Table 1; README, known facts). inf = "never" settled.
# Columns: tau Ex. 1, tau Ex. 2, tau_com Ex. 1, tau_com Ex. 2. Units: s, m, m, deg.
PAPER_TABLE1: dict[str, tuple[float, float, float, float]] = {
    "settling_time": (90.0, 507.0, 91.0, math.inf),
    "mean_abs_north": (0.5790, 2.0685, 1.2415, 13.2900),
    "mean_abs_east": (0.2766, 0.6840, 0.4529, 3.5140),
    "mean_abs_yaw": (0.2086, 0.8410, 0.2079, 0.8490),
}
AXES = ("north", "east", "yaw")
LARGE = 0.5  # |ours - paper| / paper above which a cell is marked "large"


@dataclass(frozen=True)
class Row:
    """A table row: metric key, label, display unit, factor from the stored SI value."""

    key: str
    label: str
    unit: str
    scale: float = 1.0
    paper_key: str | None = None
    fmt: str = ".4f"


DEG = 180.0 / math.pi
ROWS_T1 = (
    Row("settling_time", "settling time", "s", 1.0, "settling_time", ".1f"),
    Row("mean_abs_north", "mean deviation north", "m", 1.0, "mean_abs_north"),
    Row("mean_abs_east", "mean deviation east", "m", 1.0, "mean_abs_east"),
    Row("mean_abs_yaw", "mean deviation yaw", "deg", DEG, "mean_abs_yaw"),
)
ROWS_SETTLED = tuple(Row(f"{r.key}_settled", f"{r.label} after settling", r.unit, r.scale, r.paper_key)
                     for r in ROWS_T1[1:])
ROWS_WEIGHTS = (
    Row("theta_norm_surge", "final ‖theta_1‖ (surge)", "N", fmt=".1f"),
    Row("theta_norm_sway", "final ‖theta_2‖ (sway)", "N", fmt=".1f"),
    Row("theta_norm_yaw", "final ‖theta_3‖ (yaw)", "N m", fmt=".1f"),
    Row("theta_norm", "final ‖Theta‖ (all three)", "N, N m", fmt=".1f"),
    Row("delta_hat_final", "final delta_hat (eq. 25)", "N", fmt=".1f"),
)
TABLES = {"table1": ROWS_T1, "table1_settled": ROWS_SETTLED, "weights": ROWS_WEIGHTS}


@dataclass
class Cell:
    """Our value (mean and std over seeds), the paper's, their difference and a flag."""

    mean: float
    std: float
    n: int
    n_nan: int
    paper: float = math.nan
    flag: str = ""  # "" | "kind" (differs in kind) | "large" (> LARGE relative) | "status" (run not ok)

    @property
    def diff(self) -> float:
        if math.isfinite(self.mean) and math.isfinite(self.paper):
            return self.mean - self.paper
        return math.nan


def aggregate(values: list[float]) -> tuple[float, float, int, int]:
    """Mean, sample std (ddof 1, NaN for one value), count and NaN count, over seeds."""
    arr = np.asarray(values, dtype=float)
    ok = arr[np.isfinite(arr)]
    mean = float(ok.mean()) if ok.size else math.nan
    std = float(ok.std(ddof=1)) if ok.size > 1 else math.nan
    return mean, std, int(arr.size), int(arr.size - ok.size)


def _flag(row: Row, cell: Cell, statuses: list[str]) -> str:
    if any(s != "ok" for s in statuses):
        return "status"
    if row.key == "settling_time":
        ours_never, paper_never = cell.n_nan > 0, not math.isfinite(cell.paper)
        if ours_never != paper_never:
            return "kind"
    if math.isfinite(cell.diff) and abs(cell.diff) > LARGE * abs(cell.paper):
        return "large"
    return ""


def compute(metrics: dict[str, list[dict[str, float]]], statuses: dict[str, list[str]]
            ) -> dict[str, dict[str, dict[str, Cell]]]:
    """Cells of every table: ``out[table][row key][case key]``.

    Parameters
    ----------
    metrics : dict
        Per case key, the /metrics attributes of each seed's run.h5 (SI units).
    statuses : dict
        Per case key, each seed's run status.
    """
    out: dict[str, dict[str, dict[str, Cell]]] = {}
    for name, rows in TABLES.items():
        out[name] = {}
        for row in rows:
            out[name][row.key] = {}
            for i, case in enumerate(CASES):
                vals = [m.get(row.key, math.nan) * row.scale for m in metrics[case.key]]
                cell = Cell(*aggregate(vals))
                if row.paper_key:
                    cell.paper = PAPER_TABLE1[row.paper_key][i]
                cell.flag = _flag(row, cell, statuses[case.key])
                out[name][row.key][case.key] = cell
    return out


MARK = {"kind": "†", "large": "*", "status": "!"}
MARK_TEX = {"kind": r"$^\dagger$", "large": r"$^{*}$", "status": r"$^{!}$"}
LEGEND = ("† differs in kind (settles in one, never in the other); * differs from the paper by more than "
          f"{LARGE:.0%}; ! a run ended diverged or failed.")


def fmt_value(x: float, fmt: str, never: bool = False) -> str:
    """A number for the tables; NaN/inf is 'never' for the settling time, 'n/a' otherwise."""
    if not math.isfinite(x):
        return "never" if never else "n/a"
    return format(x, fmt)


def ours_text(row: Row, cell: Cell) -> str:
    """Our cell: mean, '± std' over seeds, and how many seeds never settled."""
    never = row.key == "settling_time"
    text = fmt_value(cell.mean, row.fmt, never)
    if math.isfinite(cell.std):
        text += f" ± {format(cell.std, row.fmt)}"
    if never and 0 < cell.n_nan < cell.n:
        text += f" ({cell.n_nan}/{cell.n} never)"
    return text


def _lines(rows: tuple[Row, ...], cells: dict[str, dict[str, Cell]], paper: bool, mark: dict[str, str]
           ) -> list[tuple[str, str, list[str]]]:
    """(row label, sub-row name, 4 cell texts) for the text tables."""
    lines = []
    for row in rows:
        label = f"{row.label} ({row.unit})"
        cs = [cells[row.key][c.key] for c in CASES]
        lines.append((label, "dpexp", [ours_text(row, c) + (mark[c.flag] if c.flag else "") for c in cs]))
        if paper and row.paper_key:
            never = row.key == "settling_time"
            lines.append(("", "paper", [fmt_value(c.paper, row.fmt, never) for c in cs]))
            lines.append(("", "difference", [fmt_value(c.diff, "+" + row.fmt) for c in cs]))
    return lines


def markdown(rows: tuple[Row, ...], cells: dict[str, dict[str, Cell]], paper: bool = True) -> str:
    """A Markdown table: the paper's four columns, dpexp / paper / difference sub-rows."""
    head = ["index", "", *[c.label for c in CASES]]
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for label, sub, texts in _lines(rows, cells, paper, MARK):
        out.append("| " + " | ".join([label, sub, *texts]) + " |")
    return "\n".join(out) + "\n"


def _tex_label(s: str) -> str:
    """A row label in LaTeX: weight norms and delta_hat as math."""
    s = re.sub(r"‖theta_(\d)‖", r"$\\|\\theta_\1\\|$", s)
    return s.replace("‖Theta‖", r"$\|\Theta\|$").replace("delta_hat", r"$\hat\delta$")


def latex(cells: dict[str, dict[str, Cell]]) -> str:
    """Table 1 and the weight norms as a LaTeX (booktabs) tabular."""
    cols = [r"$\tau$, Ex.\ 1", r"$\tau$, Ex.\ 2", r"$\tau_{com}$, Ex.\ 1", r"$\tau_{com}$, Ex.\ 2"]
    out = [r"\begin{tabular}{llrrrr}", r"\toprule", " & ".join(["index", "", *cols]) + r" \\", r"\midrule"]
    for name, paper in (("table1", True), ("table1_settled", True), ("weights", False)):
        for label, sub, texts in _lines(TABLES[name], cells[name], paper, MARK_TEX):
            texts = [t.replace("±", r"$\pm$") for t in texts]
            out.append(" & ".join([_tex_label(label), sub, *texts]) + r" \\")
        out.append(r"\midrule" if name != "weights" else r"\bottomrule")
    out.append(r"\end{tabular}")
    return "\n".join(out) + "\n"


def write_csv(path: Path, cells: dict[str, dict[str, dict[str, Cell]]]) -> Path:
    """Long-format CSV: one line per (table, index, case) with ours, std, paper, difference, flag."""
    fields = ["table", "index", "unit", "case", "law", "example", "ours", "ours_std", "n_runs",
              "n_never_or_nan", "paper", "difference", "flag"]
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(fields)
        for name, rows in TABLES.items():
            for row in rows:
                for case in CASES:
                    c = cells[name][row.key][case.key]
                    w.writerow([name, row.key, row.unit, case.key, case.law, case.example,
                                _num(c.mean), _num(c.std), c.n, c.n_nan, _num(c.paper), _num(c.diff),
                                c.flag])
    return path


def _num(x: float) -> str:
    if math.isinf(x):
        return "never"
    return "" if math.isnan(x) else repr(float(x))


def write_case_tables(out: Path, stem: str, heading: str, runs: dict[str, list], compute: Callable,
                      markdown: Callable, write_csv: Callable
                      ) -> tuple[list[Path], dict[str, dict[str, Cell]]]:
    """<stem>.csv and <stem>.md (under ``## heading``) of a table with a line per case; return the files and
    the cells.

    Parameters
    ----------
    out : Path
        Directory for the files.
    stem : str
        The files' name without its extension (``comparison``, ``thrusters``).
    heading : str
        The Markdown file's heading.
    runs : dict
        Per case key, each seed's :class:`dpexp.io.store.RunResult`.
    compute, markdown, write_csv : callable
        The table's ``compute(runs)``, ``markdown(cells, runs)`` and ``write_csv(path, cells, runs)``.
    """
    cells = compute(runs)
    md = Path(out) / f"{stem}.md"
    md.write_text(f"## {heading}\n\n" + markdown(cells, runs))
    return [write_csv(Path(out) / f"{stem}.csv", cells, runs), md], cells


def write_tables(out: Path, cells: dict[str, dict[str, dict[str, Cell]]]) -> list[Path]:
    """table1.csv, table1.md and table1.tex in ``out``."""
    out = Path(out)
    md = ["## Table 1 (mean deviation = mean |e| over the whole run)\n", markdown(ROWS_T1, cells["table1"]),
          "\n## Table 1b (mean deviation = mean |e| after the settling time)\n",
          markdown(ROWS_SETTLED, cells["table1_settled"]),
          "\n## Final adaptive weights (the paper shows them only as curves, Fig. D)\n",
          markdown(ROWS_WEIGHTS, cells["weights"], paper=False), "\n" + LEGEND + "\n"]
    (out / "table1.md").write_text("".join(md))
    (out / "table1.tex").write_text(latex(cells))
    return [write_csv(out / "table1.csv", cells), out / "table1.md", out / "table1.tex"]


def figure_info(example: int, runs: dict[str, list], duration: float) -> list[str]:
    """The text box of Fig. ``example``: its set-up and Table 1's settling times, dpexp beside the paper."""
    first = runs[f"proposed_example{example}"][0]
    lines = [f"Example {example}: ship {first.attrs.get('ship', '?')}, sea {first.attrs.get('sea', '?')}",
             f"sensors {first.attrs.get('sensors', '?')}, seed 0, horizon {duration:g} s",
             f"wave model: {first.attrs.get('wave_model', '?')}", "",
             r"solid: proposed $\tau$ (Hu et al. 2019, eqs. 10-26)",
             r"dashed: baseline $\tau_\mathrm{com}$ (eqs. 36-37)", "", "Table 1 values (dpexp / paper):"]
    for law in ("proposed", "baseline"):
        m = runs[f"{law}_example{example}"][0].metrics
        i = [c.key for c in CASES].index(f"{law}_example{example}")
        ts = m.get("settling_time", math.nan)
        paper = PAPER_TABLE1["settling_time"][i]
        lines.append(f"  {law}: settling {ts:.1f} s / {paper:g} s" if math.isfinite(ts)
                     else f"  {law}: settling never / {paper:g} s")
    return [ln.replace("inf s", "never") for ln in lines]
