"""Metric-against-gain plots from a sweep's ``metrics.csv`` (``dpexp report sweep DIR``).

``metrics.csv`` has one row per run: ``job``, ``run_dir``, ``status``, one column per override key (e.g.
``controller.K2`` = "[4e6,4e6,4e9]", ``sim.seed`` = "3") and one column per metric (dpexp.core.metrics.UNITS).

How the gain axes are chosen:

- an override column is a *gain* if all its values are numbers; a list is read as its first entry
  (the surge gain, e.g. K2[0]); if a numeric column whose name ends in ``scale`` varies, it is used
  instead of the list columns (a sweep that scales a whole gain vector writes such a column);
- ``sim.seed`` (any key ending in ``seed``) is averaged over: points show mean ± std over seeds;
- an override with text values (e.g. ``controller`` = proposed, baseline) splits the data into one line
  (1-D) or one heat map (2-D) per value;
- one varying gain gives a line plot, two a heat map; more are refused (exit 2).

Runs whose status is not ``ok`` are left out and counted in the title. Yaw metrics are shown in degrees.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

RESERVED = ("job", "run_dir", "status")
DEFAULT_METRICS = ("settling_time", "mean_abs_north", "mean_abs_east", "mean_abs_yaw", "theta_norm")


class SweepInputError(ValueError):
    """A sweep directory or metric the plots cannot use (reported as one line, exit 2)."""


def number(value) -> float | None:
    """A csv override value as a number: a scalar, or a list's first entry; None for text."""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value)
    text = str(value).strip()
    try:
        return float(text)
    except ValueError:
        pass
    try:
        parsed = json.loads(text)
    except ValueError:
        return None
    if isinstance(parsed, list) and parsed and isinstance(parsed[0], (int, float)):
        return float(parsed[0])
    return None


def metric_units() -> dict[str, str]:
    """Units of every metric name (dpexp.core.metrics.UNITS)."""
    from dpexp.core.metrics import UNITS

    return dict(UNITS)


def display(metric: str, values: np.ndarray, units: dict[str, str]) -> tuple[np.ndarray, str]:
    """Values and unit for display: yaw metrics from rad to deg."""
    unit = units.get(metric, "")
    if "rad" in unit:
        return values * 180.0 / math.pi, unit.replace("rad", "deg")
    return values, unit


def read_table(directory: Path):
    """The sweep's metrics.csv as a DataFrame (strings kept as strings); SweepInputError (one line) if
    it is missing, cannot be parsed or is not a dpexp sweep table. Rows of unreadable runs are kept
    (their status is not ``ok``, so the plots leave them out and count them)."""
    import pandas as pd

    path = Path(directory) / "metrics.csv"
    if not Path(directory).is_dir():
        raise SweepInputError(f"sweep: '{directory}' is not a directory")
    if not path.is_file():
        raise SweepInputError(f"sweep: no metrics.csv in '{directory}'")
    try:
        table = pd.read_csv(path, dtype=str, keep_default_na=False, encoding="utf-8")
    except pd.errors.EmptyDataError:
        raise SweepInputError(f"{path}: cannot be read (empty file); rebuild it with: dpexp sweep collect "
                              f"{directory}") from None
    except (ValueError, OSError, pd.errors.ParserError) as err:  # UnicodeDecodeError is a ValueError
        reason = (str(err).strip().splitlines() or [""])[0][:160]
        raise SweepInputError(f"{path}: cannot be read ({type(err).__name__}: {reason}); rebuild it with: "
                              f"dpexp sweep collect {directory}") from None
    missing = [c for c in RESERVED if c not in table.columns]
    if missing:
        raise SweepInputError(f"{path}: cannot be read (no column {', '.join(missing)}: not a dpexp sweep "
                              f"table); rebuild it with: dpexp sweep collect {directory}")
    if table.empty:
        raise SweepInputError(f"sweep: {path} has no rows")
    return table


def axes_of(table, units: dict[str, str]) -> tuple[list[str], list[str], list[str]]:
    """(gain columns, categorical columns, seed columns) among the override columns that vary."""
    overrides = [c for c in table.columns if c not in RESERVED and c not in units]
    varying = [c for c in overrides if table[c].nunique() > 1]
    seeds = [c for c in varying if c.endswith("seed")]
    numeric = [c for c in varying if c not in seeds and all(number(v) is not None for v in table[c])]
    scales = [c for c in numeric if c.endswith("scale")]
    gains = numeric
    if scales:  # a scale column stands for the list-valued gains it scales
        gains = scales + [c for c in numeric if c not in scales and not table[c].str.startswith("[").any()]
    text = [c for c in varying if c not in seeds and c not in numeric]
    return gains, text, seeds


def _float(value: str) -> float:
    """A csv cell as a number; NaN for an empty, null or unparsable cell."""
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def _values(frame, metric: str) -> np.ndarray:
    return np.array([_float(v) for v in frame[metric]])


def _stats(frame, gains: list[str], metric: str) -> dict[tuple, tuple[float, float, int]]:
    """Per gain point: mean, std (ddof 1 over seeds; NaN for one run) and count of finite values."""
    keys = [tuple(number(v) for v in row) for row in frame[gains].itertuples(index=False)]
    vals = _values(frame, metric)
    out = {}
    for key in sorted(set(keys)):
        sel = vals[[k == key for k in keys]]
        ok = sel[np.isfinite(sel)]
        out[key] = (float(ok.mean()) if ok.size else math.nan,
                    float(ok.std(ddof=1)) if ok.size > 1 else math.nan, int(ok.size))
    return out


def _line(ax, frame, gain: str, metric: str, units, label: str | None) -> None:
    stats = _stats(frame, [gain], metric)
    x = np.array([k[0] for k in stats])
    mean, std, _ = (np.array(v) for v in zip(*stats.values(), strict=True))
    y, unit = display(metric, mean, units)
    e, _ = display(metric, np.nan_to_num(std), units)
    line = ax.errorbar(x, y, yerr=e if np.any(std > 0) else None, marker="o", ms=4, capsize=3, label=label)
    missing = ~np.isfinite(y)
    if missing.any():  # marked on the bottom edge: never settled (or NaN) at these gains
        what = "never settled" if metric == "settling_time" else "NaN"
        ax.plot(x[missing], np.zeros(missing.sum()), "x", color=line[0].get_color(), ms=8,
                transform=ax.get_xaxis_transform(), clip_on=False,
                label=f"{label}: {what}" if label else what)
    if x.size > 1 and x.min() > 0 and x.max() / x.min() > 20:
        ax.set_xscale("log")
    ax.set_xlabel(_gain_label(gain))
    ax.set_ylabel(f"{metric} ({unit})")
    ax.grid(True, lw=0.4, alpha=0.6)


def _gain_label(gain: str) -> str:
    return gain if gain.endswith("scale") else f"{gain} (first entry if a list)"


def _heat(fig, ax, frame, gains: list[str], metric: str, units) -> None:
    stats = _stats(frame, gains, metric)
    xs = sorted({k[0] for k in stats})
    ys = sorted({k[1] for k in stats})
    grid = np.full((len(ys), len(xs)), np.nan)
    for (gx, gy), (mean, _, _) in stats.items():
        grid[ys.index(gy), xs.index(gx)] = mean
    grid, unit = display(metric, grid, units)
    ax.set_facecolor("0.85")
    mesh = ax.pcolormesh(np.arange(len(xs) + 1) - 0.5, np.arange(len(ys) + 1) - 0.5,
                         np.ma.masked_invalid(grid), cmap="viridis", shading="flat")
    finite = grid[np.isfinite(grid)]
    mid = float(np.median(finite)) if finite.size else 0.0
    for (iy, ix), v in np.ndenumerate(grid):
        text = f"{v:.3g}" if np.isfinite(v) else ("never" if metric == "settling_time" else "n/a")
        ax.text(ix, iy, text, ha="center", va="center", fontsize="x-small",
                color="black" if not np.isfinite(v) or v > mid else "white")
    ax.set_xticks(range(len(xs)), [f"{v:g}" for v in xs], rotation=45)
    ax.set_yticks(range(len(ys)), [f"{v:g}" for v in ys])
    ax.set_xlabel(_gain_label(gains[0]))
    ax.set_ylabel(_gain_label(gains[1]))
    fig.colorbar(mesh, ax=ax, label=f"{metric} ({unit})")


def _groups(table, text: list[str]) -> list[tuple[str | None, object]]:
    if not text:
        return [(None, table)]
    return [(", ".join(f"{c}={v}" for c, v in zip(text, key if isinstance(key, tuple) else (key,),
                                                      strict=True)), frame)
            for key, frame in table.groupby(text if len(text) > 1 else text[0], sort=True)]


def plot_metric(table, metric: str, out: Path, units: dict[str, str], gains, text, seeds,
                dropped: int) -> list[Path]:
    """One metric: a line plot (one gain) or heat maps (two gains); PNG and PDF in ``out``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups = _groups(table, text)
    n = 1 if len(gains) == 1 else len(groups)
    fig, axes = plt.subplots(1, n, figsize=(6.4 * n, 4.8), layout="constrained", squeeze=False)
    for i, (label, frame) in enumerate(groups):
        if len(gains) == 1:
            _line(axes[0, 0], frame, gains[0], metric, units, label)
        else:
            _heat(fig, axes[0, i], frame, gains, metric, units)
            axes[0, i].set_title(label or "", fontsize="small")
    if len(gains) == 1 and axes[0, 0].get_legend_handles_labels()[0]:
        axes[0, 0].legend(fontsize="small")
    extra = f"; mean ± std over {', '.join(seeds)}" if seeds else ""
    extra += f"; {dropped} run(s) not ok, left out" if dropped else ""
    fig.suptitle(f"{metric} against {' and '.join(gains)}{extra}", fontsize="medium")
    files = [Path(out) / f"{metric}.{ext}" for ext in ("png", "pdf")]
    for path in files:
        fig.savefig(path, dpi=110)
    plt.close(fig)
    return files


def plot_sweep(directory: Path, metric: str | None = None, out: Path | None = None) -> list[Path]:
    """Plots of ``metric`` (or the Table 1 metrics and ||Theta||) against the swept gains.

    Parameters
    ----------
    directory : Path
        A sweep directory holding ``metrics.csv``.
    metric : str, optional
        A metric column (dpexp.core.metrics.UNITS); default: settling time, mean deviations, ||Theta||.
    out : Path, optional
        Where the plots go; default ``DIR/plots``.
    """
    table = read_table(Path(directory))
    units = metric_units()
    present = [c for c in table.columns if c in units]
    if metric is not None and metric not in present:
        raise SweepInputError(f"--metric: '{metric}' is not a column of metrics.csv; allowed: "
                              + ", ".join(present))
    metrics = [metric] if metric else [m for m in DEFAULT_METRICS if m in present]
    if not metrics:
        raise SweepInputError("sweep: metrics.csv has no metric columns")
    ok = table[table["status"] == "ok"] if "status" in table.columns else table
    gains, text, seeds = axes_of(table, units)
    if not 1 <= len(gains) <= 2:
        names = ", ".join(gains) or "none"
        raise SweepInputError(f"sweep: {len(gains)} numeric override keys vary ({names}); "
                              "the plots need one (line) or two (heat map)")
    if ok.empty:
        raise SweepInputError("sweep: no run in metrics.csv has status ok")
    out = Path(out) if out is not None else Path(directory) / "plots"
    out.mkdir(parents=True, exist_ok=True)
    files: list[Path] = []
    for m in metrics:
        files += plot_metric(ok, m, out, units, gains, text, seeds, len(table) - len(ok))
    return files
