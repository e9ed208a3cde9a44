"""Figures 1 and 2 of the report: panels A-E of Hu, Du & Krstic (2019), Figs. for Examples 1 and 2.

Panels (as in the paper): A the low-frequency disturbance d(t) = (d1, d2, d3) in the body frame;
B x, y, psi; C u, v, r; D the norms of the NN weights ||theta_i|| of both laws; E tau of both laws.
The proposed law tau (eqs. 10-26) is drawn solid, the baseline tau_com (eqs. 36-37) dashed. Everything
is read from the run files' signals (seed 0); inside the files it is SI and radians, here converted
to kN, kN m and degrees for display, in the style of :mod:`dpexp.apps.report.style`.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from dpexp.apps.report import style
from dpexp.io.store import RunResult

LAW_LABELS = {"proposed": r"proposed $\tau$", "baseline": r"baseline $\tau_\mathrm{com}$"}  # in figures
STYLE = {"proposed": {"color": "C0", "ls": "-", "label": f"{LAW_LABELS['proposed']} (eqs. 10-26)"},
         "baseline": {"color": "C3", "ls": "--", "label": f"{LAW_LABELS['baseline']} (eqs. 36-37)"}}
RAD2DEG = 180.0 / np.pi
PANELS = "ABCDE"
TITLES = {
    "A": r"A  low-frequency disturbance $d(t)$, body frame",
    "B": r"B  position and heading $\eta = (x, y, \psi)$",
    "C": r"C  velocities $\nu = (u, v, r)$",
    "D": r"D  norms of the NN weights $\|\hat\theta_i\|$",
    "E": r"E  control force and moment $\tau$",
}
PANEL_HEIGHT = 3.0  # in: one panel file, and one panel of the composite figure
INFO_WIDTH = 38  # characters per line of the composite's information box


def series(key: str, run: RunResult) -> list[tuple[np.ndarray, str, str]]:
    """The three (values, axis label in mathtext, unit) series of panel ``key`` from one run, in display
    units: forces and moments in kN and kN m (:data:`dpexp.apps.report.style.FORCE_UNITS`), angles in
    degrees."""
    s = run.signals
    kn = style.FORCE_SCALE
    if key == "A":
        d = s["disturbance"] * kn
        return [(d[:, i], f"$d_{i + 1}$", style.FORCE_UNITS[i]) for i in range(3)]
    if key == "B":
        e = s["eta"]
        return [(e[:, 0], "$x$", "m"), (e[:, 1], "$y$", "m"), (e[:, 2] * RAD2DEG, r"$\psi$", "deg")]
    if key == "C":
        n = s["nu"]
        return [(n[:, 0], "$u$", "m/s"), (n[:, 1], "$v$", "m/s"), (n[:, 2] * RAD2DEG, "$r$", "deg/s")]
    if key == "D":
        th = s.get("controller/theta")
        norms = np.linalg.norm(th, axis=2) * kn if th is not None else np.full((s["time"].size, 3), np.nan)
        return [(norms[:, i], rf"$\|\hat\theta_{i + 1}\|$", style.FORCE_UNITS[i]) for i in range(3)]
    t = s["tau"] * kn
    return [(t[:, i], rf"$\tau_{i + 1}$", style.FORCE_UNITS[i]) for i in range(3)]


def _band(key: str, run: RunResult) -> list[float] | None:
    """The settling band (m, m, deg) of panel B, from the stored config (Hu et al. 2019, Table 1)."""
    if key != "B":
        return None
    from omegaconf import OmegaConf

    band = OmegaConf.create(run.config).sim.get("settle_band", [3.0, 3.0, 1.0])
    return [float(b) for b in band]


def draw_panel(fig, key: str, runs: dict[str, RunResult], after: float = 0.1, bands: dict | None = None,
               legend: bool = True) -> None:
    """Draw panel ``key`` (A-E) of both laws into ``fig`` (a Figure or SubFigure): three stacked axes.

    Panel E gets a second column with t >= ``after`` x horizon: the initial transient of tau is one to
    two orders of magnitude larger than its steady value and would hide it. ``bands`` (per law, the
    :func:`dpexp.apps.report.mc_bands.band` of its Monte Carlo runs) adds mean +- one std over the seeds,
    shaded in the law's colour, under the seed-0 lines. ``legend``: the panel's legend below it.
    """
    cols = 2 if key == "E" else 1
    axes = fig.subplots(3, cols, sharex="col", squeeze=False)
    lines = {law: series(key, run) for law, run in runs.items()}
    band = _band(key, next(iter(runs.values())))
    for i in range(3):
        name, unit = next(iter(lines.values()))[i][1:]
        for j in range(cols):
            ax = axes[i, j]
            for law, run in runs.items():
                t, y = run.signals["time"], lines[law][i][0]
                keep = t >= t[0] + after * (t[-1] - t[0]) if j else np.ones(t.size, bool)
                ax.plot(t[keep], y[keep], lw=0.9, **STYLE[law])
                _shade(ax, t, keep, (bands or {}).get(law, {}).get(key), i, law)
            if band is not None:
                for sign in (1, -1):
                    ax.axhline(sign * band[i], color="0.45", lw=0.7, ls=":",
                               label="settling band (Table 1)" if sign == 1 else None)
            ax.set_ylabel(f"{name} ({unit})")
    for j in range(cols):
        axes[-1, j].set_xlabel("time $t$ (s)")
    if cols == 2:
        axes[0, 0].set_title("whole run")
        axes[0, 1].set_title(f"after the transient ($t \\geq$ {after:.0%} of the run)")
    if legend:
        style.legend_below(fig, axes.ravel(), ncol=2)
    fig.suptitle(TITLES[key], x=0.02, ha="left")


def _shade(ax, t: np.ndarray, keep: np.ndarray, band, i: int, law: str) -> None:
    """Mean +- one std over seeds of series ``i`` (a band of :mod:`dpexp.apps.report.mc_bands`, in the
    display units of :func:`series`), if its time grid is the line's."""
    if band is None or band[0].shape[1] != t.size:
        return
    mean, std = band[0][i], band[1][i]
    ax.fill_between(t[keep], (mean - std)[keep], (mean + std)[keep], color=STYLE[law]["color"], alpha=0.2,
                    lw=0, label=f"{law}: mean ± 1 std over seeds")


def _info(fig, lines: list[str], legend_from: list) -> None:
    """The information box: ``lines`` (wrapped) and the legend of every panel's axes ``legend_from``."""
    import textwrap

    ax = fig.subplots()
    ax.axis("off")
    text = "\n".join(textwrap.fill(line, INFO_WIDTH, subsequent_indent="  ") for line in lines)
    ax.text(0.0, 1.0, text, va="top", ha="left", fontsize=5.5, family="monospace", transform=ax.transAxes)
    style.legend_below(fig, legend_from, ncol=1)


def build_figure(runs: dict[str, RunResult], info: list[str], bands: dict | None = None):
    """The composite figure, two journal columns wide: panels A-E in a 3 x 2 grid of subfigures (E and the
    information box ``info`` with the one legend of all panels in the last row); ``bands`` as
    :func:`draw_panel`'s. Call inside
    :func:`dpexp.apps.report.style.journal`."""
    fig = style.pyplot().figure(figsize=style.figsize(2, 3 * PANEL_HEIGHT), layout="constrained")
    rows = fig.subfigures(3, 1, hspace=0.02)
    subs = [*rows[0].subfigures(1, 2, wspace=0.02), *rows[1].subfigures(1, 2, wspace=0.02),
            *rows[2].subfigures(1, 2, wspace=0.02, width_ratios=(2.6, 1))]
    for key, sub in zip(PANELS, subs, strict=False):
        draw_panel(sub, key, runs, bands=bands, legend=False)
    _info(subs[5], info, [ax for sub in subs[:5] for ax in sub.axes])
    return fig


def write_figure(out: Path, number: int, runs: dict[str, RunResult], info: list[str],
                 inputs: list[Path] = (), bands: dict | None = None) -> list[Path]:
    """fig<number>.png/.pdf (panels A-E and an information box, two columns wide) and one PNG and one
    PDF per panel, fig<number>_<A..E>.png/.pdf (A-D one column wide, E with its two columns two).

    Parameters
    ----------
    out : Path
        Directory for the files.
    number : int
        1 for Example 1, 2 for Example 2 (as the paper's figures of its two examples).
    runs : dict
        ``{"proposed": RunResult, "baseline": RunResult}`` (seed 0 of each law).
    info : list of str
        Lines for the information box (case, horizon, wave model).
    inputs : list of Path
        The run files drawn; when given and every figure file is newer than them (and than this
        module and the style module), nothing is redrawn.
    bands : dict or None
        Per law, mean +- one std over the Monte Carlo seeds (:func:`draw_panel`); their run files belong
        in ``inputs``.
    """
    out = Path(out)
    files = [out / f"fig{number}.{ext}" for ext in ("png", "pdf")]
    files += [out / f"fig{number}_{key}.{ext}" for key in PANELS for ext in ("png", "pdf")]
    if inputs and style.fresh(files, [Path(__file__), *inputs]):
        return files
    plt = style.pyplot()
    with style.journal():
        fig = build_figure(runs, info, bands)
        style.save(fig, out, f"fig{number}")
        plt.close(fig)
        for key in PANELS:
            size = style.figsize(2 if key == "E" else 1, PANEL_HEIGHT)
            fig = plt.figure(figsize=size, layout="constrained")
            draw_panel(fig, key, runs, bands=bands)
            style.save(fig, out, f"fig{number}_{key}")
            plt.close(fig)
    return files


def diagnostics(run: RunResult, tail: float = 0.2) -> dict[str, float]:
    """Checks from a run's logged signals (0.5 s samples), for the report's notes.

    Returns
    -------
    dict
        ``theta_growth``: relative growth of ||Theta|| over the last ``tail`` of the run (NaN without
        weights); ``meas_{north,east,yaw}``: mean |measured eta| after the settling time (m, m, deg);
        ``sig_{north,east,yaw}``: mean |eta| over the whole run from the log, to compare with /metrics.
    """
    s, out = run.signals, {}
    t = s["time"]
    th = s.get("controller/theta")
    if th is not None and t.size > 1:
        norm = np.linalg.norm(th.reshape(t.size, -1), axis=1)
        k = int(np.searchsorted(t, t[-1] - tail * (t[-1] - t[0])))
        out["theta_growth"] = float((norm[-1] - norm[k]) / norm[-1]) if norm[-1] > 0 else math.nan
    else:
        out["theta_growth"] = math.nan
    ts = run.metrics.get("settling_time", math.nan)
    scale = np.array([1.0, 1.0, RAD2DEG])
    after = t >= ts if math.isfinite(ts) else np.zeros(t.size, bool)
    meas = s.get("eta_measured", s["eta"])
    span = t[-1] - t[0] if t.size > 1 else math.nan
    for i, axis in enumerate(("north", "east", "yaw")):
        out[f"meas_{axis}"] = float(np.mean(np.abs(meas[after, i]))) * scale[i] if after.any() else math.nan
        e = np.abs(s["eta"][:, i])
        out[f"sig_{axis}"] = float(np.sum(0.5 * (e[1:] + e[:-1]) * np.diff(t)) / span)
    return out


def settled_by(run) -> tuple[str, float, float]:
    """Which axis set the settling time, from the logged signals: (axis, the last time it was outside
    its band (s), its peak |error| after it first entered the band (m or deg)); ('', NaN, NaN) when
    every axis is always inside or the run never settles."""
    from omegaconf import OmegaConf

    sim = OmegaConf.create(run.config).sim
    s, scale = run.signals, np.array([1.0, 1.0, RAD2DEG])
    err = (s["eta"] - np.array([*sim.eta_d[:2], math.radians(sim.eta_d[2])])) * scale
    err[:, 2] = (err[:, 2] + 180.0) % 360.0 - 180.0
    out = np.abs(err) > np.asarray(sim.settle_band, dtype=float)
    last = [s["time"][np.flatnonzero(out[:, i])[-1]] if out[:, i].any() else -math.inf for i in range(3)]
    i = int(np.argmax(last))
    if not math.isfinite(last[i]) or out[-1].any():
        return "", math.nan, math.nan
    first = int(np.argmax(~out[:, i]))
    return ("north", "east", "yaw")[i], float(last[i]), float(np.abs(err[first:, i]).max())
