"""The tornado chart of the unknowns (:mod:`dpexp.apps.report.unknowns`): per cell of Table 1 (Hu, Du &
Krstic 2019, Table 1; rows: settling time and the mean deviations, columns: the four cases) a bar per
modelling choice from the smallest to the largest change of that cell over the choice's variants, in
per cent of the report's value, the choices ordered by influence (largest at the top)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from dpexp.apps.report import cases as cs
from dpexp.apps.report import unknowns as un

if TYPE_CHECKING:
    from matplotlib.figure import Figure

COLOURS = ("tab:red", "tab:purple", "tab:blue")  # the cell only grows, grows or shrinks, only shrinks


def spans(res: un.Result) -> tuple[list[str], dict[tuple[str, str], list[tuple[float, float, str]]]]:
    """The choices by influence (largest first) and, per cell, a (low %, high %, note) per choice: the
    span of 100 (variant / default - 1) over its variants and 0; ``note`` names a variant that turns a
    settling time into 'never' (or back), whose change is not a number."""
    default = res.cells[un.DEFAULT.label]

    def weight(c: un.Choice) -> float:
        return max(un.influence(res.cells[v.label], default) for v in c.variants)

    ranked = sorted(res.choices, key=weight, reverse=True)
    out: dict[tuple[str, str], list[tuple[float, float, str]]] = {}
    for key, ref in default.items():
        bars = []
        for c in ranked:
            changes, notes = [0.0], []
            for v in c.variants:
                ours = res.cells[v.label][key]
                if math.isfinite(ours) and math.isfinite(ref) and ref:
                    changes.append(100.0 * (ours / ref - 1.0))
                elif math.isfinite(ours) != math.isfinite(ref):
                    notes.append(f"{v.label}: {'never' if math.isfinite(ref) else 'settles'}")
            bars.append((min(changes), max(changes), "; ".join(notes)))
        out[key] = bars
    return [c.name for c in ranked], out


def _mathtext(label: str) -> str:
    """A case's column heading (``tau_com, Ex. 1``) with the law's symbol in mathtext."""
    law, _, example = label.partition(", ")
    return {"tau": r"$\tau$", "tau_com": r"$\tau_\mathrm{com}$"}.get(law, law) + f", {example}"


def draw(res: un.Result) -> Figure:
    """The figure: a 4 x 4 grid of tornado panels (rows: Table 1's indices, columns: the cases)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from dpexp.apps.report.style import figsize

    names, bars = spans(res)
    fig, axes = plt.subplots(len(un.ROWS_T1), len(cs.CASES), figsize=figsize(2, 9.0), layout="constrained",
                             sharey=True)
    ys = list(range(len(names)))[::-1]
    for i, row in enumerate(un.ROWS_T1):
        for j, case in enumerate(cs.CASES):
            ax = axes[i, j]
            ref = res.cells[un.DEFAULT.label][(row.key, case.key)]
            for y, (lo, hi, note) in zip(ys, bars[(row.key, case.key)], strict=True):
                ax.barh(y, hi - lo, left=lo, color=COLOURS[(lo < 0.0) - (hi > 0.0) + 1], alpha=0.75)
                if note:
                    ax.text(0.02, y, note.replace("; ", "\n"), va="center", fontsize=5,
                            transform=ax.get_yaxis_transform())
            ax.axvline(0.0, color="k", lw=0.8)
            head = f"{row.label.removeprefix('mean deviation ')}, {_mathtext(case.label)}"
            ax.set_title(f"{head}\nreport: {ref:.4g} {row.unit}" if math.isfinite(ref)
                         else f"{head}\nreport: never", fontsize=7)
            ax.grid(True, axis="x", alpha=0.3)
            ax.tick_params(labelsize=6)
            if i == len(un.ROWS_T1) - 1:
                ax.set_xlabel("change (%)", fontsize=7)
    axes[0, 0].set_yticks(ys, names)
    for ax in axes[:, 0]:
        ax.tick_params(axis="y", labelsize=6)
    fig.suptitle("Unknowns, one at a time: the span of each choice's effect on every Table 1 cell, in % of "
                 "the report's value\n(Hu et al. 2019, Table 1; seed 0). Red: the cell only grows over the "
                 "choice's variants, blue: only shrinks, purple: both", fontsize=8)
    return fig
