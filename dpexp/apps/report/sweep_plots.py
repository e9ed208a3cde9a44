"""Metric plots from a sweep's ``metrics.csv`` (``dpexp report sweep DIR``): laws, ships and seas side by
side, and metrics against the swept gains.

``metrics.csv`` has one row per run: ``job``, ``run_dir``, ``status`` (and ``point`` in a swept batched
grid), one column per override key (e.g. ``controller.K2`` = "[4e6,4e6,4e9]", ``sim.seed`` = "3") and one
column per metric (dpexp.core.metrics.UNITS).

How the axes are chosen, among the override columns that vary (``job``, ``point``, ``run_dir`` and
``status`` never are axes):

- ``sim.seed`` (any key ending in ``seed``) is the replicate axis: averaged over. Each point shows the
  mean over its seeds and the 95 % Student-t interval of that mean (:func:`dpexp.apps.report.montecarlo.
  summarize`); the title says over how many seeds;
- a key is *numeric* if all its values are numbers; a list is read as its first entry (the surge gain,
  e.g. K2[0]); if a numeric column whose name ends in ``scale`` varies, it is used instead of the list
  columns (a sweep that scales a whole gain vector writes such a column);
- any other key is *categorical* (``controller``, ``ship``, ``sea``, ...);
- no numeric key: means with intervals per category, the law (``controller``) side by side in colour,
  the single runs as dots; one numeric key: lines with interval bands, one per category; two: heat maps
  of the mean, one per category; more are refused (exit 2).

Runs whose status is not ``ok`` are left out and counted in the title, as are NaN values (a settling time
that never came), which are left out of the means. Yaw metrics are shown in degrees.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from dpexp.apps.report import sweep_draw as sd

RESERVED = ("job", "run_dir", "status")  # the columns every sweep table has
INTERNAL = (*RESERVED, "point")  # never an axis: "point" is a batched grid's point index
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
    overrides = [c for c in table.columns if c not in INTERNAL and c not in units]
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


def _keys(frame, columns: list[str], numeric: bool) -> list[tuple]:
    convert = number if numeric else str
    return [tuple(convert(v) for v in row) for row in frame[columns].itertuples(index=False)]


def _by(keys: list[tuple], values: np.ndarray) -> dict[tuple, np.ndarray]:
    return {k: values[[key == k for key in keys]] for k in set(keys)}


def _label(columns: list[str], key: tuple) -> str | None:
    return ", ".join(f"{sd.key_label(c)} {v}" for c, v in zip(columns, key, strict=True)) or None


def _categories(fig, frame, text: list[str], values, metric: str, seeds, dropped) -> str:
    """The categorical plot (:func:`dpexp.apps.report.sweep_draw.draw_categories`); returns its title."""
    law = next((c for c in text if c in sd.LAW_KEYS), None)
    others = [c for c in text if c != law]
    keys = _keys(frame, [*others, *([law] if law else [])], numeric=False)
    stats = sd.summaries(keys, values)
    groups = list(dict.fromkeys(k[:len(others)] for k in stats))
    laws = list(dict.fromkeys(k[-1] for k in stats)) if law else [None]
    ax = fig.subplots()
    sd.draw_categories(ax, groups, laws, stats, _by(keys, values), metric)
    ax.set_xlabel(" / ".join(sd.key_label(c) for c in others) or "")
    if law:
        ax.legend(title=sd.key_label(law))
    what = " and ".join(sd.key_label(c) for c in text) or "all runs"
    return f"by {what}: {sd.computed(stats, seeds, True, dropped, metric)}; dots: single runs"


def _lines(fig, frame, gain: str, text: list[str], values, metric: str, seeds, dropped) -> str:
    """One line per category against one numeric key; returns the title."""
    ax = fig.subplots()
    cats = _keys(frame, text, numeric=False)
    gains = _keys(frame, [gain], numeric=True)
    every = {}
    for i, cat in enumerate(dict.fromkeys(cats)):
        sel = np.array([c == cat for c in cats])
        stats = sd.summaries([g for g, s in zip(gains, sel, strict=True) if s], values[sel])
        sd.draw_line(ax, stats, f"C{i}", _label(text, cat), metric)
        every.update({(*cat, *k): v for k, v in stats.items()})
    ax.set_xlabel(sd.key_label(gain))
    if ax.get_legend_handles_labels()[0]:
        ax.legend()
    return f"against {sd.key_label(gain)}: {sd.computed(every, seeds, True, dropped, metric)}"


def _heats(fig, frame, gains: list[str], text: list[str], values, label: str, metric, seeds, dropped
           ) -> str:
    """One heat map per category on two numeric keys; returns the title."""
    cats = _keys(frame, text, numeric=False)
    points = _keys(frame, gains, numeric=True)
    order = list(dict.fromkeys(cats))
    axes = np.atleast_1d(fig.subplots(math.ceil(len(order) / 2), min(2, len(order)), squeeze=False)).ravel()
    every = {}
    for cat in order:
        sel = np.array([c == cat for c in cats])
        every[cat] = sd.summaries([p for p, s in zip(points, sel, strict=True) if s], values[sel])
    means = np.array([s.mean for stats in every.values() for s in stats.values()])
    limits = (float(np.nanmin(means)), float(np.nanmax(means))) if np.isfinite(means).any() else None
    for ax, cat in zip(axes, order, strict=False):
        sd.draw_heat(fig, ax, every[cat], metric, label, limits)
        ax.set_xlabel(sd.key_label(gains[0]))
        ax.set_ylabel(sd.key_label(gains[1]))
        ax.set_title(_label(text, cat) or "")
    for ax in axes[len(order):]:
        ax.set_visible(False)
    every = {(*cat, *k): v for cat, stats in every.items() for k, v in stats.items()}
    axes_text = f"{sd.key_label(gains[0])} and {sd.key_label(gains[1])}"
    return f"against {axes_text}; cells: {sd.computed(every, seeds, False, dropped, metric)}"


def build_metric(table, metric: str, units: dict[str, str], gains, text, seeds, dropped: int):
    """One metric's figure: categories (no numeric key), lines (one) or heat maps (two); call inside
    :func:`dpexp.apps.report.style.journal`. Returns the figure."""
    from dpexp.apps.report import style

    values, unit = display(metric, np.array([_float(v) for v in table[metric]]), units)
    label = sd.metric_label(metric, unit)
    cats = len(set(_keys(table, text, numeric=False)))
    panels = cats if len(gains) == 2 else 1
    columns = 2 if panels > 1 or (not gains and cats > 6) else 1
    fig = style.pyplot().figure(figsize=style.figsize(columns, 0.6 + 2.4 * math.ceil(panels / 2)),
                                layout="constrained")
    if not gains:
        title = _categories(fig, table, text, values, metric, seeds, dropped)
    elif len(gains) == 1:
        title = _lines(fig, table, gains[0], text, values, metric, seeds, dropped)
    else:
        title = _heats(fig, table, gains, text, values, label, metric, seeds, dropped)
    if len(gains) < 2:
        fig.axes[0].set_ylabel(label)
    style.suptitle(fig, f"{label} {title}", columns)
    return fig


def plot_metric(table, metric: str, out: Path, units: dict[str, str], gains, text, seeds,
                dropped: int) -> list[Path]:
    """:func:`build_metric`'s figure as ``<metric>.png`` (300 dpi) and ``<metric>.pdf`` in ``out``."""
    from dpexp.apps.report import style

    with style.journal():
        fig = build_metric(table, metric, units, gains, text, seeds, dropped)
        try:
            return style.save(fig, out, metric)
        finally:
            style.pyplot().close(fig)


def plot_sweep(directory: Path, metric: str | None = None, out: Path | None = None) -> list[Path]:
    """Plots of ``metric`` (or the Table 1 metrics and ||Theta||) by the swept keys, averaged over seeds.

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
    if len(gains) > 2:
        raise SweepInputError(f"sweep: {len(gains)} numeric override keys vary ({', '.join(gains)}); "
                              "the plots need at most two (none: categories, one: lines, two: heat maps)")
    if ok.empty:
        raise SweepInputError("sweep: no run in metrics.csv has status ok")
    out = Path(out) if out is not None else Path(directory) / "plots"
    out.mkdir(parents=True, exist_ok=True)
    files: list[Path] = []
    for m in metrics:
        files += plot_metric(ok, m, out, units, gains, text, seeds, len(table) - len(ok))
    return files
