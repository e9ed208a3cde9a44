"""The report's unknowns part (:mod:`dpexp.apps.report.unknowns`): its runs, ``unknowns.csv``, the
tornado chart (:mod:`dpexp.apps.report.tornado`) and its section of report.md."""

from __future__ import annotations

import csv
import math
from collections.abc import Iterator
from pathlib import Path

from dpexp.apps.report import cases as cs
from dpexp.apps.report import unknowns as un
from dpexp.io.atomic import atomic_write

FIELDS = ["kind", "choice", "keys", "variant", "overrides", "horizon_s", "window", "example", "law",
          "index", "unit", "value", "report_default", "delta", "rel_delta", "paper", "log_error_paper",
          "distance"]
SUBDIR = "unknowns"  # <out>/unknowns/<variant>/<case>/run.h5


def jobs_of(out: Path, duration: float, extra: tuple[str, ...], variant: un.Variant) -> list[cs.Job]:
    """The four paper cases' seed-0 jobs of ``variant``: the report's own runs (Table 1's) when it needs
    none, else its runs under ``<out>/unknowns/<slug>/``: composed with the user's overrides ``extra``
    and the variant's group overrides (:func:`dpexp.apps.report.overrides.compose_case`, cached), then
    the variant's value overrides set on that copy (:func:`dpexp.apps.report.overrides.set_values`:
    composing each variant again would cost most of the analysis's time)."""
    from dpexp.apps.report.overrides import compose_case, set_values
    from dpexp.io.store import config_text

    dur = duration if variant.duration is None else variant.duration
    groups = tuple(o for o in variant.overrides if "." not in o.split("=", 1)[0])
    values = [o for o in variant.overrides if o not in groups]
    jobs = []
    for case in cs.CASES:
        own = tuple(cs.overrides(case, dur, 0))
        applied, base = compose_case(own, case.feed, (*extra, *groups))
        cfg = set_values(base, values)
        path = (cs.run_dir(out, case, 0) if not variant.runs else Path(out) / SUBDIR / variant.slug()
                / case.key) / "run.h5"
        jobs.append(cs.Job(case, 0, [*own, *applied, *values], config_text(cfg), path, cfg))
    return jobs


def _metrics(jobs: list[cs.Job]) -> dict[str, dict[str, float]]:
    """Per case key, the run's /metrics (empty for a run that failed or cannot be read)."""
    from dpexp.io.store import RunFileError, read_header

    out = {}
    for job in jobs:
        try:
            head = read_header(job.path)
            out[job.case.key] = head.metrics if head.status == "ok" else {}
        except RunFileError:
            out[job.case.key] = {}
    return out


def _ensure(res: un.Result, variants: list[un.Variant], out: Path, duration: float,
            extra: tuple[str, ...], progress: bool) -> None:
    """Run what is missing of ``variants`` (in parallel, the batched path), then read their cells."""
    from dpexp.apps.report.batched import run_jobs

    per = {v.label: jobs_of(out, duration, extra, v) for v in variants}
    fresh = {j.path: j for js in per.values() for j in js if j.path not in {k.path for k in res.jobs}}
    todo = [j for j in fresh.values() if not j.reusable]
    if todo:
        run_jobs(todo, progress)
    res.jobs += list(fresh.values())
    res.ran += todo
    for v in variants:
        res.cells[v.label] = un.cell_values(_metrics(per[v.label]), v.window)


def run(out: Path, duration: float, extra: tuple[str, ...] = (), progress: bool = False) -> un.Result:
    """Every one-at-a-time variant, then the search's combinations (:func:`dpexp.apps.report.unknowns.
    search_plan`): run or reused, each variant's cells read.

    Parameters
    ----------
    out : Path
        The report directory (Table 1's runs must exist: they are the default).
    duration : float
        The report's horizon (s).
    extra : tuple of str
        The user's config overrides (the report's default).
    progress : bool
        A progress bar over the runs.
    """
    from dpexp.apps.report.overrides import compose_case

    first = cs.CASES[0]
    _, base = compose_case(tuple(cs.overrides(first, duration, 0)), first.feed, tuple(extra))
    res = un.Result(un.choices(base))
    _ensure(res, [un.DEFAULT, *res.variants()], out, duration, extra, progress)
    res.combos = un.search_plan(res)
    _ensure(res, res.combos, out, duration, extra, progress)
    return res


def _num(x: float) -> str:
    return "never" if math.isinf(x) or (isinstance(x, float) and math.isnan(x)) else repr(float(x))


def _short(x: float) -> str:
    return "never" if not math.isfinite(x) else f"{x:.4g}"


def _rows(res: un.Result) -> Iterator[tuple[str, str, str, un.Variant]]:
    """(kind, choice, keys, variant) per variant line of the CSV, the default first."""
    yield "default", un.DEFAULT.label, "", un.DEFAULT
    for c in res.choices:
        for v in c.variants:
            yield "one at a time", c.name, c.keys, v
    best = res.closest()
    for v in res.combos:
        yield "closest combination" if v is best else "combination", v.choice, "", v


def write_csv(path: Path, res: un.Result, duration: float) -> Path:
    """unknowns.csv: one line per (variant, Table 1 cell), atomically."""
    default = res.cells[un.DEFAULT.label]

    def write(tmp: Path) -> None:
        with open(tmp, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(FIELDS)
            for kind, choice, keys, v in _rows(res):
                cells, dist = res.cells[v.label], un.distance(res.cells[v.label])
                for row, case in un.CELLS:
                    k = (row.key, case.key)
                    ours, ref, p = cells[k], default[k], un.paper(*k)
                    both = math.isfinite(ours) and math.isfinite(ref) and ref != 0.0
                    w.writerow([kind, choice, keys, v.label, " ".join(v.overrides),
                                f"{v.duration if v.duration is not None else duration:g}", v.window,
                                case.example, case.law, row.key, row.unit, _num(ours), _num(ref),
                                repr(ours - ref) if both else "", repr(ours / ref - 1.0) if both else "",
                                _num(p), f"{un.log_error(ours, p):.6g}", f"{dist:.6g}"])

    return atomic_write(path, write)


def markdown(res: un.Result) -> list[str]:
    """report.md's lines: a line per variant (distance, influence, its largest effect) and the closest
    combination."""
    default = res.cells[un.DEFAULT.label]
    lines = ["| choice | keys | report value | variant | distance to paper | influence | largest effect |",
             "|" + "---|" * 7,
             f"| report default | | | | {un.distance(default):.3f} | 0 | |"]
    for c in res.choices:
        for v in c.variants:
            cells = res.cells[v.label]
            key = max(cells, key=lambda k, cells=cells: abs(un.log_error(cells[k], default[k])))
            ours, ref = cells[key], default[key]
            what = f"{key[0]}, {cs.case_by_key(key[1]).label}: {_short(ref)} -> {_short(ours)}"
            lines.append(f"| {c.name} | `{c.keys}` | {c.default} | {v.label} | {un.distance(cells):.3f} "
                         f"| {un.influence(cells, default):.3f} | {what} |")
    best = res.closest()
    horizon = "the report's" if best.duration is None else f"{best.duration:g} s"
    window = {"run": "the whole run", "settled": "after settling"}[best.window]
    lines += ["", f"Closest to the paper's Table 1 of the single variants and {len(res.combos)} "
              f"combinations: **{best.label}** (overrides `{' '.join(best.overrides) or 'none'}`, horizon "
              f"{horizon}, mean deviation over {window}): distance {un.distance(res.cells[best.label]):.3f} "
              f"against the default's {un.distance(default):.3f} (an analysis; the defaults stay the "
              "paper's printed values)."]
    return lines


def write(out: Path, res: un.Result, duration: float) -> tuple[list[Path], list[str]]:
    """unknowns.csv, fig_unknowns.png/.pdf (the tornado chart); return the files and report.md's section."""
    from dpexp.apps.report import tornado
    from dpexp.apps.report.style import write_png_pdf

    out = Path(out)
    files = [write_csv(out / "unknowns.csv", res, duration)]
    files += write_png_pdf(out, "fig_unknowns", lambda: tornado.draw(res), [], tornado.__file__)
    text = ["## The unknowns: modelling choices the paper does not fix", "",
            "One at a time, each choice's variants added to the report's config (seed 0, the paper's four "
            f"cases; runs in `unknowns/<variant>/`; this call ran {len(res.ran)} of {len(res.jobs)}, the "
            "default's being Table 1's own), then a search over the most influential ones "
            "(`dpexp.apps.report.unknowns`). Distance: RMS over Table 1's 16 cells of ln(dpexp / paper), "
            "a settling time that never comes on one side only counting ln 10; influence: the same "
            "against the report's default. Every cell of every variant is in `unknowns.csv`; the tornado "
            "chart `fig_unknowns.png` shows each choice's change of each cell.", "", *markdown(res), ""]
    return files, text
