"""The observer figure of the report: a passive observer's estimates against the truth for one run.

Columns: eta = (x, y, psi) over the whole run and in a window of the second half (true low-frequency eta,
the estimate eta_hat and, faintly, the raw measurement the observer reads); nu = (u, v, r) likewise; the
earth-fixed bias estimate b_hat against the logged bias part of the disturbance and the whole
low-frequency disturbance d, both rotated from body to earth axes by R(psi) with the true heading (the
observer's b_hat stands for every load its model M nu' = -D nu + R^T b + tau lacks). SI in the file,
kN, kN m and degrees on the axes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from dpexp.apps.report import style
from dpexp.apps.report.figures import RAD2DEG
from dpexp.apps.report.style import write_png_pdf
from dpexp.io.store import RunResult

WINDOW = 120.0  # s: the zoom window, ending at the end of the run
TRUE = {"color": "k", "lw": 1.0, "label": "true (low-frequency)"}
HAT = {"color": "C1", "lw": 0.9, "ls": "--", "label": "observer estimate"}
ALL_LOADS = r"all loads $R(\psi)\,d$ (what $\hat b$ models)"
TRUE_BIAS = r"true bias $b = R(\psi)\,d_\mathrm{bias}$"
MEAS = {"color": "0.6", "lw": 0.5, "alpha": 0.6, "label": "measurement (raw)"}
COLUMNS = (r"$\eta$, whole run", r"$\eta$, last {w:g} s", r"$\nu$, whole run", r"$\nu$, last {w:g} s",
           r"bias $\hat b$, earth axes")


def rotate_to_earth(body: np.ndarray, psi: np.ndarray) -> np.ndarray:
    """R(psi) v for each sample: a body-frame (N, 3) force/moment series in earth axes."""
    c, s = np.cos(psi), np.sin(psi)
    return np.stack([c * body[:, 0] - s * body[:, 1], s * body[:, 0] + c * body[:, 1], body[:, 2]], axis=1)


def _columns(run: RunResult) -> list[list[tuple[str, str, list[tuple[np.ndarray, dict]]]]]:
    """Per figure column, its three (axis name, unit, [(values, style)]) rows in display units."""
    s = run.signals
    ang = np.array([1.0, 1.0, RAD2DEG])
    eta, hat, meas = s["eta"] * ang, s["observer/eta_hat"] * ang, s["eta_measured"] * ang
    nu, nu_hat = s["nu"] * ang, s["observer/nu_hat"] * ang
    psi = s["eta"][:, 2]
    kn = style.FORCE_SCALE
    bias = rotate_to_earth(s["disturbance_parts/bias"], psi) * kn if "disturbance_parts/bias" in s else None
    total = rotate_to_earth(s["disturbance"], psi) * kn
    eta_cols = [(n, u, [(meas[:, i], MEAS), (eta[:, i], TRUE), (hat[:, i], HAT)])
                for i, (n, u) in enumerate((("$x$", "m"), ("$y$", "m"), (r"$\psi$", "deg")))]
    nu_cols = [(n, u, [(nu[:, i], TRUE), (nu_hat[:, i], HAT)])
               for i, (n, u) in enumerate((("$u$", "m/s"), ("$v$", "m/s"), ("$r$", "deg/s")))]
    b_cols = []
    for i, (n, u) in enumerate((("$b_N$", "kN"), ("$b_E$", "kN"), (r"$b_\psi$", "kN m"))):
        lines = [(total[:, i], {"color": "C2", "lw": 0.8, "label": ALL_LOADS})]
        if bias is not None:
            lines.append((bias[:, i], {"color": "k", "lw": 1.0, "label": TRUE_BIAS}))
        lines.append((s["observer/b_hat"][:, i] * kn, {**HAT, "label": r"observer $\hat b$"}))
        b_cols.append((n, u, lines))
    return [eta_cols, eta_cols, nu_cols, nu_cols, b_cols]


def bias_errors(run: RunResult) -> dict[str, float]:
    """rms of b_hat - R(psi) d (all loads) and of b_hat - R(psi) d_bias (the Markov bias alone) over the
    second half of a run, surge/north and sway/east together (N); NaN for a missing signal."""
    s = run.signals
    t, psi = s["time"], s["eta"][:, 2]
    half = t >= t[0] + 0.5 * (t[-1] - t[0])
    out = {}
    for name, key in (("all_loads", "disturbance"), ("bias", "disturbance_parts/bias")):
        if key not in s or "observer/b_hat" not in s:
            out[name] = float("nan")
            continue
        err = s["observer/b_hat"][half, :2] - rotate_to_earth(s[key], psi)[half, :2]
        out[name] = float(np.sqrt(np.mean(err ** 2)))
    return out


def _limits(lines: list[tuple[np.ndarray, dict]], keep: np.ndarray) -> tuple[float, float] | None:
    """y-limits from the estimate and the truth only (the raw measurement may swing wider)."""
    vals = np.concatenate([v[keep] for v, st in lines if st is not MEAS])
    vals = vals[np.isfinite(vals)]
    if not vals.size:
        return None
    lo, hi = float(vals.min()), float(vals.max())
    pad = 0.08 * (hi - lo) if hi > lo else max(abs(hi), 1e-9) * 0.1
    return lo - pad, hi + pad


def build_observer_figure(run: RunResult, title: str):
    """The figure (3 rows x 5 columns, see the module docstring) of one observer run."""
    t = run.signals["time"]
    zoom = t >= t[-1] - WINDOW
    fig, axes = style.pyplot().subplots(3, 5, figsize=style.figsize(2, 5.2), layout="constrained",
                                        sharex="col")
    for j, column in enumerate(_columns(run)):
        keep = zoom if j in (1, 3) else np.ones(t.size, bool)
        for i, (name, unit, lines) in enumerate(column):
            ax = axes[i, j]
            for values, kw in lines:
                ax.plot(t[keep], values[keep], **kw)
            lim = _limits(lines, keep)
            if lim is not None and j in (1, 3):
                ax.set_ylim(*lim)
            ax.set_ylabel(f"{name} ({unit})")
        axes[0, j].set_title(COLUMNS[j].format(w=WINDOW))
        axes[-1, j].set_xlabel("time $t$ (s)")
    style.legend_below(fig, axes[0, [0, 4]], ncol=3)
    style.suptitle(fig, title)
    return fig


def write_observer_figure(out: Path, run: RunResult, title: str, inputs: list[Path] = ()) -> list[Path]:
    """fig_observer.png and fig_observer.pdf in ``out``; not redrawn when newer than ``inputs``.

    Parameters
    ----------
    out : Path
        Directory for the files.
    run : RunResult
        A run with an observer (``/observer/eta_hat``, ``nu_hat``, ``b_hat`` logged).
    title : str
        The figure's title (case, ship and sea, the observer's errors).
    inputs : list of Path
        The run file drawn; when every figure file is newer than it and this module, nothing is redrawn.
    """
    return write_png_pdf(out, "fig_observer", lambda: build_observer_figure(run, title), inputs, __file__)
