"""The polar DP capability plot, in the style of DNV-ST-0111 (2021) [2.8]: the limiting wind speed
(m/s) radially, with the Beaufort numbers of the scale as rings, against the direction the environment
comes from, 0 deg (head-on) at the top, clockwise (90 deg: from starboard). One closed curve per law and
level: the static capability dashed, the dynamic one solid with markers (a law's static curve is drawn
once when every law has the same, i.e. the same ship and thrusters). It reads only the capability table
(capability.csv's columns), so what is drawn is what the CSV says.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from dpexp.apps.report import style
from dpexp.physics.capability import get_scale


def curve(table: pd.DataFrame, law: str, column: str) -> tuple[np.ndarray, np.ndarray]:
    """(theta in rad, r) of one law's column, sorted by direction and closed (the first point repeated)
    when the directions span the full turn in more than two points."""
    rows = table[table["law"] == law].sort_values("direction")
    theta, r = np.deg2rad(rows["direction"].to_numpy(float)), rows[column].to_numpy(float)
    if theta.size > 2:
        theta, r = np.append(theta, theta[0] + 2 * np.pi), np.append(r, r[0])
    return theta, r


def _static_shared(table: pd.DataFrame, laws: list[str]) -> bool:
    first = curve(table, laws[0], "static_wind_speed")[1]
    return all(np.array_equal(curve(table, law, "static_wind_speed")[1], first) for law in laws[1:])


def _rings(ax, levels: str, top: float) -> None:
    """Rings at the scale's Beaufort wind speeds up to ``top``, labelled with the Beaufort number and
    the speed along a ray near the top (BF 1 and 2, close to the centre, unlabelled)."""
    speeds = get_scale(levels).wind_speed
    shown = [(n, v) for n, v in enumerate(speeds) if n > 0 and v <= top + 1e-9]
    ax.set_rgrids([v for _, v in shown], labels=[f"BF {n}  {v:g}" if n > 2 else "" for n, v in shown],
                  angle=15.0, fontsize=5.5, color="0.25")
    for label in ax.get_yticklabels():
        label.set_bbox({"facecolor": "white", "alpha": 0.7, "edgecolor": "none", "pad": 0.5})
    ax.set_rlim(0.0, top * 1.02)
    ax.set_rlabel_position(15.0)
    ax.text(np.deg2rad(15.0), top * 1.1, "wind speed (m/s)", fontsize="x-small", ha="left", color="0.25")


def build_plot(table: pd.DataFrame, title: str, levels: str = "dnv_st_0111"):
    """The capability plot of ``table`` (one row per law and direction, columns ``law``, ``direction``,
    ``static_wind_speed``, ``dynamic_wind_speed``) as a matplotlib Figure, one journal column wide (call
    inside :func:`dpexp.apps.report.style.journal`)."""
    laws = list(dict.fromkeys(table["law"]))
    fig = style.pyplot().figure(figsize=style.figsize(1, 4.2), layout="constrained")
    ax = fig.add_subplot(projection="polar")
    ax.set_theta_zero_location("N")
    ax.set_theta_direction(-1)
    ax.set_thetagrids(np.arange(0, 360, 30), [f"{d}°" for d in range(0, 360, 30)])
    shared = _static_shared(table, laws)
    for i, law in enumerate(laws):
        color = f"C{i}"
        if not shared or i == 0:
            label = "static (all laws)" if shared and len(laws) > 1 else f"{law}: static"
            ax.plot(*curve(table, law, "static_wind_speed"), ls="--", lw=1.0,
                    color="0.35" if shared and len(laws) > 1 else color, label=label)
        ax.plot(*curve(table, law, "dynamic_wind_speed"), ls="-", lw=1.2, marker="o", ms=2.5, color=color,
                label=f"{law}: dynamic")
    top = float(np.nanmax(table[["static_wind_speed", "dynamic_wind_speed"]].to_numpy(float)))
    _rings(ax, levels, max(top, get_scale(levels).wind_speed[1]))
    style.suptitle(fig, title, columns=1)
    fig.legend(loc="lower center", ncol=2, frameon=False, bbox_to_anchor=(0.5, -0.005))
    fig.get_layout_engine().set(rect=(0, 0.1, 1, 0.9))
    return fig


def write_plot(out: Path, table: pd.DataFrame, title: str, levels: str = "dnv_st_0111") -> list[Path]:
    """``capability.png`` (300 dpi) and ``capability.pdf`` in ``out``, each written atomically, in the style
    of :mod:`dpexp.apps.report.style`."""
    with style.journal():
        fig = build_plot(table, title, levels)
        try:
            return style.save(fig, out, "capability")
        finally:
            style.pyplot().close(fig)
