"""The drawing of ``dpexp report sweep``: axis labels and titles (mathtext, what was computed), statistics
over seeds per point of a sweep, and the three kinds of axes (:mod:`dpexp.apps.report.sweep_plots`
chooses which).

- :func:`draw_categories`: no numeric swept key. One position per value of the categorical keys (law,
  ship, sea, ...), the law (``controller``) side by side in colour inside each group of the others; a
  marker at the mean over seeds with its 95 % Student-t interval, the single runs as small dots.
- :func:`draw_line`: one numeric key. The mean over seeds against it, one line per value of the
  categorical keys, the 95 % interval as a band.
- :func:`draw_heat`: two numeric keys. A heat map of the mean over seeds, one per value of the
  categorical keys.

Values are in display units (:func:`dpexp.apps.report.sweep_plots.display`) before they come here.
"""

from __future__ import annotations

import math

import numpy as np

from dpexp.apps.report import montecarlo as mc

LAW_KEYS = ("controller",)  # the categorical key drawn side by side in colour, when swept
KEY_LABELS = {"controller.K1_scale": "$K_1$ scale", "controller.K2_scale": "$K_2$ scale",
              "controller.Gamma_scale": r"$\Gamma$ scale", "controller.dead_zone_scale": "dead-zone scale",
              "controller.K1": r"$K_{1}$ (surge entry)", "controller.K2": r"$K_{2}$ (surge entry)",
              "controller.gamma1": r"$\gamma_1$", "controller.rho": r"$\rho$", "controller": "law"}


def key_label(key: str) -> str:
    """An axis label for an override key: mathtext for the gains, never a literal underscore."""
    if key in KEY_LABELS:
        return KEY_LABELS[key]
    return key.replace("_", " ")


NAMES = {"settling_time": ("settling time", None), "theta_norm": (r"$\|\hat\Theta\|_F$", "N, N m"),
         "delta_hat_final": (r"final $\hat\delta$", None), "mean_abs_north": ("mean |north error|", None),
         "mean_abs_east": ("mean |east error|", None), "mean_abs_yaw": ("mean |yaw error|", None)}


def metric_label(metric: str, unit: str) -> str:
    """An axis label for a metric and its display unit: plain words or mathtext, no literal underscore."""
    name, fixed = NAMES.get(metric, (metric.replace("_", " "), None))
    unit = (fixed or unit).replace("^2", "$^2$")
    return f"{name} ({unit})" if unit else name


def computed(stats: dict, seeds: list[str], interval: bool, dropped: int, metric: str) -> str:
    """What a plot shows, for its title: the mean over how many seeds, the interval, what was left out."""
    counts = sorted({s.n for s in stats.values()})
    if counts[-1] <= 1:
        text = "one run per point, no interval"
    else:
        span = f"{counts[0]}" if len(counts) == 1 else f"{counts[0]}-{counts[-1]}"
        what = "seeds" if seeds else "runs"
        text = f"mean over {span} {what}" + (f" ({', '.join(seeds)})" if seeds else "")
        text += ", 95 % CI (Student t)" if interval else ""
    nan, total = sum(s.n_nan for s in stats.values()), sum(s.n for s in stats.values())
    if nan:
        text += (f"; {nan} of {total} runs {'never settled' if metric == 'settling_time' else 'NaN'}, "
                 "left out of the means")
    return text + (f"; {dropped} run(s) not ok, left out" if dropped else "")


def summaries(keys: list[tuple], values: np.ndarray) -> dict[tuple, mc.Summary]:
    """Per distinct key, the :func:`dpexp.apps.report.montecarlo.summarize` of its values: mean, sample
    std, runs, NaN runs and the 95 % Student-t interval of the mean (NaN below two values). Numeric keys
    in ascending order, any other in the order they first appear (the sweep's order)."""
    numeric = all(isinstance(v, float) for key in keys for v in key)
    order = sorted(set(keys)) if numeric else list(dict.fromkeys(keys))
    return {key: mc.summarize(values[[k == key for k in keys]]) for key in order}


def _never(metric: str) -> str:
    return "never settled" if metric == "settling_time" else "NaN"


def draw_categories(ax, groups: list[tuple], laws: list, stats: dict[tuple, mc.Summary],
                    points: dict[tuple, np.ndarray], metric: str) -> None:
    """Means with 95 % intervals and the single runs, one position per group, the laws side by side.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Where to draw.
    groups : list of tuple
        The values of the non-law categorical keys, one tuple per position on the x axis.
    laws : list
        The law values (one colour each); ``[None]`` when no law key is swept.
    stats, points : dict
        Per (group + law) key, the :class:`~dpexp.apps.report.montecarlo.Summary` and the single values.
    metric : str
        The metric's name (a settling time that never came is marked "never settled").
    """
    width = 0.7 / len(laws)
    rng = np.random.default_rng(0)  # fixed jitter: the same file for the same table
    for j, law in enumerate(laws):
        x0 = np.arange(len(groups)) - 0.35 + width * (j + 0.5)
        colour = f"C{j}"
        for x, group in zip(x0, groups, strict=True):
            key = (*group, law) if law is not None else group
            if key not in stats:
                continue
            s, vals = stats[key], points[key]
            ok = vals[np.isfinite(vals)]
            ax.plot(x + rng.uniform(-0.25, 0.25, ok.size) * width, ok, ".", ms=2.5, color=colour, alpha=0.5)
            if math.isfinite(s.mean):
                yerr = [[s.mean - s.lo], [s.hi - s.mean]] if math.isfinite(s.lo) else None
                ax.errorbar(x, s.mean, yerr=yerr, fmt="o", ms=4, capsize=3, color=colour, lw=1.0)
            else:
                ax.plot(x, 0.0, "x", color=colour, ms=6, transform=ax.get_xaxis_transform(), clip_on=False)
                ax.annotate(_never(metric), (x, 0.0), xycoords=("data", "axes fraction"), xytext=(0, 4),
                            textcoords="offset points", ha="center", fontsize="x-small", color=colour)
        if law is not None:
            ax.plot([], [], "o", ms=4, color=colour, label=str(law))  # the legend's entry
    ax.set_xticks(range(len(groups)), [" / ".join(str(v) for v in g) or "all runs" for g in groups])
    ax.set_xlim(-0.6, len(groups) - 0.4)
    ax.grid(False, axis="x")


def draw_line(ax, stats: dict[tuple, mc.Summary], colour: str, label: str | None, metric: str) -> None:
    """The mean over seeds against one numeric key (``stats`` keyed by 1-tuples), its 95 % interval as a
    band; points where every run is NaN marked on the bottom edge."""
    x = np.array([k[0] for k in stats])
    mean = np.array([s.mean for s in stats.values()])
    lo = np.array([s.lo for s in stats.values()])
    hi = np.array([s.hi for s in stats.values()])
    ax.plot(x, mean, "o-", ms=3, color=colour, label=label)
    band = np.isfinite(lo) & np.isfinite(hi)
    if band.any():
        ax.fill_between(x, np.where(band, lo, np.nan), np.where(band, hi, np.nan), color=colour, alpha=0.2,
                        lw=0)
    missing = ~np.isfinite(mean)
    if missing.any():
        what = _never(metric)
        ax.plot(x[missing], np.zeros(missing.sum()), "x", color=colour, ms=6,
                transform=ax.get_xaxis_transform(), clip_on=False,
                label=f"{label}: {what}" if label else what)
    if x.size > 1 and x.min() > 0 and x.max() / x.min() > 20:
        ax.set_xscale("log")


def draw_heat(fig, ax, stats: dict[tuple, mc.Summary], metric: str, label: str,
              limits: tuple[float, float] | None = None) -> None:
    """A heat map of the mean over seeds on the grid of two numeric keys (``stats`` keyed by 2-tuples),
    each cell's value written in it ("never" / "n/a" for a cell whose runs are all NaN); ``limits``: the
    colour scale's (the same for every panel of a figure), default the cells' range."""
    xs = sorted({k[0] for k in stats})
    ys = sorted({k[1] for k in stats})
    grid = np.full((len(ys), len(xs)), np.nan)
    for (gx, gy), s in stats.items():
        grid[ys.index(gy), xs.index(gx)] = s.mean
    ax.set_facecolor("0.85")
    mesh = ax.pcolormesh(np.arange(len(xs) + 1) - 0.5, np.arange(len(ys) + 1) - 0.5,
                         np.ma.masked_invalid(grid), cmap="viridis", shading="flat",
                         vmin=limits[0] if limits else None, vmax=limits[1] if limits else None)
    finite = grid[np.isfinite(grid)]
    mid = float(np.median(finite)) if finite.size else 0.0
    for (iy, ix), v in np.ndenumerate(grid):
        text = f"{v:.4g}" if np.isfinite(v) else ("never" if metric == "settling_time" else "n/a")
        ax.text(ix, iy, text, ha="center", va="center", fontsize=5.5,
                color="black" if not np.isfinite(v) or v > mid else "white")
    ax.set_xticks(range(len(xs)), [f"{v:g}" for v in xs], rotation=45)
    ax.set_yticks(range(len(ys)), [f"{v:g}" for v in ys])
    ax.grid(False)
    fig.colorbar(mesh, ax=ax, label=label)
