"""The thruster figure of the report: commanded against applied force and each thruster's thrust against
its maximum, for one run with ``actuators=thrusters``.

Columns: the force and moment the law commands (``/tau``) and the one the thrusters give
(``/actuators/tau_applied``), surge, sway and yaw, over the first :data:`WINDOW` seconds and over the rest
of the run (the rest on its own scale: after the approach the forces are tens of times smaller); then
each thruster's thrust (``/actuators/thrust``) against its limits +-``/actuators/thrust_max`` over the
first :data:`WINDOW` seconds, two columns of thrusters. Grey bands: a thrust limit of the allocation is
active (``/actuators/saturated``). SI in the file, kN and kN m on the axes
(:mod:`dpexp.apps.report.style`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from dpexp.apps.report import style
from dpexp.apps.report.style import write_png_pdf
from dpexp.io.store import RunResult

WINDOW = 40.0  # s: the approach, where the thrust limits bite (saturation ends after 7 s at scale 0.3)
TAU = {"color": "C0", "lw": 1.0, "label": r"commanded $\tau$ (law)"}
APPLIED = {"color": "C3", "lw": 0.9, "ls": "--", "label": r"applied $u = B(\alpha)\,T$ (thrusters)"}
THRUST = {"color": "C2", "lw": 1.0, "label": "thrust $T_i$"}
LIMIT = {"color": "k", "lw": 0.8, "ls": ":", "label": r"$\pm T_{\max,i}$"}
SAT = {"color": "0.85", "zorder": 0, "label": "thrust limit active"}
DOFS = tuple((f"{dof} $\\tau_{i + 1}$, $u_{i + 1}$", unit, style.FORCE_SCALE)
             for i, (dof, unit) in enumerate(zip(("surge", "sway", "yaw"), style.FORCE_UNITS, strict=True)))


def thruster_names(config: str) -> list[str]:
    """'T<i> <type> (x, y) m' for each thruster in service, in the logged order (ship.thrusters less
    actuators.failed), from a run's stored config."""
    from omegaconf import OmegaConf

    c = OmegaConf.create(config)
    failed = set(c.actuators.get("failed", []) or [])
    return [f"T{i + 1} {t.type} ({t.x:g}, {t.y:g}) m" for i, t in enumerate(c.ship.thrusters)
            if i not in failed]


def saturated_spans(t: np.ndarray, flag: np.ndarray) -> list[tuple[float, float]]:
    """The (start, end) times of each run of samples where ``flag`` > 0, each widened by half a sample."""
    on = np.concatenate([[False], np.asarray(flag) > 0, [False]])
    edges = np.flatnonzero(np.diff(on.astype(int)))
    half = 0.5 * float(t[1] - t[0]) if t.size > 1 else 0.0
    pairs = zip(edges[::2], edges[1::2], strict=True)
    return [(float(t[a]) - half, float(t[b - 1]) + half) for a, b in pairs]


def _shade(ax, spans: list[tuple[float, float]], lo: float, hi: float) -> None:
    for k, (a, b) in enumerate(spans):
        if b >= lo and a <= hi:
            ax.axvspan(max(a, lo), min(b, hi), **{**SAT, "label": SAT["label"] if k == 0 else None})


def _forces(axes, run: RunResult, spans: list[tuple[float, float]]) -> None:
    """Columns 0 and 1: commanded against applied force, the first WINDOW s and the rest of the run."""
    s = run.signals
    t = s["time"]
    for j, keep in enumerate((t <= WINDOW, t >= WINDOW)):
        for i, (name, unit, scale) in enumerate(DOFS):
            ax = axes[i][j]
            ax.plot(t[keep], s["tau"][keep, i] * scale, **TAU)
            ax.plot(t[keep], s["actuators/tau_applied"][keep, i] * scale, **APPLIED)
            _shade(ax, spans, float(t[keep][0]), float(t[keep][-1]))
            ax.set_ylabel(f"{name} ({unit})")
        axes[0][j].set_title(f"force, first {WINDOW:g} s" if j == 0 else f"force, {WINDOW:g} s to the end")
        axes[len(DOFS) - 1][j].set_xlabel("time $t$ (s)")


def _thrusts(axes, run: RunResult, spans: list[tuple[float, float]]) -> None:
    """Columns 2 and 3: each thruster's thrust against its limits over the first WINDOW s."""
    s = run.signals
    t = s["time"]
    keep = t <= WINDOW
    thrust, tmax = s["actuators/thrust"] / 1e3, np.asarray(s["actuators/thrust_max"]) / 1e3
    names = thruster_names(run.config)
    rows = (len(names) + 1) // 2
    for k, name in enumerate(names):
        ax = axes[k % rows][2 + k // rows]
        ax.plot(t[keep], thrust[keep, k], **THRUST)
        for sign in (1.0, -1.0):
            ax.axhline(sign * tmax[k], **{**LIMIT, "label": LIMIT["label"] if sign > 0 else None})
        _shade(ax, spans, 0.0, WINDOW)
        ax.set_ylim(-1.15 * tmax[k], 1.15 * tmax[k])
        ax.set_ylabel(f"$T_{{{name.split()[0][1:]}}}$ (kN)")
        ax.set_title(f"{name}\nmax {tmax[k]:.0f} kN", fontsize="small")
    for col in (2, 3):
        used = [r for r in range(rows) if (col - 2) * rows + r < len(names)]
        axes[used[-1]][col].set_xlabel("time $t$ (s)")


def build_thruster_figure(run: RunResult, title: str):
    """The figure (see the module docstring) of one thruster run: max(3, ceil(n/2)) rows x 4 columns."""
    s = run.signals
    spans = saturated_spans(s["time"], s["actuators/saturated"])
    n = s["actuators/thrust"].shape[1]
    rows = max(len(DOFS), (n + 1) // 2)
    fig, axes = style.pyplot().subplots(rows, 4, figsize=style.figsize(2, 1.5 * rows + 0.9),
                                        layout="constrained", squeeze=False)
    used = {(i, j) for i in range(len(DOFS)) for j in (0, 1)}
    used |= {(k % ((n + 1) // 2), 2 + k // ((n + 1) // 2)) for k in range(n)}
    for i in range(rows):
        for j in range(4):
            axes[i][j].set_visible((i, j) in used)
    _forces(axes, run, spans)
    _thrusts(axes, run, spans)
    style.legend_below(fig, [axes[0][0], axes[0][2]], ncol=3)
    style.suptitle(fig, title)
    return fig


def write_thruster_figure(out: Path, run: RunResult, title: str, inputs: list[Path] = ()) -> list[Path]:
    """fig_thrusters.png and fig_thrusters.pdf in ``out``; not redrawn when newer than ``inputs``.

    Parameters
    ----------
    out : Path
        Directory for the files.
    run : RunResult
        A run with ``actuators=thrusters`` (``/actuators/*`` logged).
    title : str
        The figure's title (case, ship, thrust scale, saturation).
    inputs : list of Path
        The run file drawn; when every figure file is newer than it and this module, nothing is redrawn.
    """
    return write_png_pdf(out, "fig_thrusters", lambda: build_thruster_figure(run, title), inputs, __file__)
