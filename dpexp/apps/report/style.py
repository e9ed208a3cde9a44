"""The one figure style of dpexp: every figure the report, the capability study and the sweep plots write
is drawn and saved through this module.

Journal-ready by construction: TrueType (Type 42) fonts in PDF and PostScript, never Type 3
(``pdf.fonttype`` = ``ps.fonttype`` = 42); a Times-like serif (STIX, shipped with matplotlib) with
STIX mathtext, so labels are written as mathtext (``$\\tau_1$``, ``$\\|\\hat\\theta_1\\|$``) and match
the text; 7-8 pt type at print size; widths of one journal column (:data:`ONE_COLUMN`, 3.5 in) or two
(:data:`TWO_COLUMN`, 7.2 in); PNG at :data:`PNG_DPI` (300) beside a vector PDF of every figure. Forces
and moments are drawn in kN and kN m everywhere (:data:`FORCE_UNITS`).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path

ONE_COLUMN = 3.5  # in: one column of a two-column journal page
TWO_COLUMN = 7.2  # in: the full text width
PNG_DPI = 300
FORCE_SCALE = 1e-3  # N -> kN (and N m -> kN m)
FORCE_UNITS = ("kN", "kN", "kN m")
RC = {
    "pdf.fonttype": 42, "ps.fonttype": 42,
    "font.family": "serif", "font.serif": ["STIXGeneral", "DejaVu Serif"],
    "mathtext.fontset": "stix",
    "font.size": 8, "axes.titlesize": 8, "axes.labelsize": 8, "figure.titlesize": 8,
    "xtick.labelsize": 7, "ytick.labelsize": 7, "legend.fontsize": 7,
    "axes.linewidth": 0.6, "lines.linewidth": 1.0, "lines.markersize": 4,
    "xtick.major.width": 0.6, "ytick.major.width": 0.6, "xtick.major.size": 3, "ytick.major.size": 3,
    "axes.grid": True, "grid.linewidth": 0.4, "grid.alpha": 0.5,
    "axes.formatter.use_mathtext": True, "axes.formatter.limits": (-4, 5),
    "legend.framealpha": 0.85, "legend.handlelength": 1.8,
    "savefig.dpi": PNG_DPI, "figure.dpi": 100,
}


def figsize(columns: int, height: float) -> tuple[float, float]:
    """A figure size (in) one (``columns=1``, 3.5 in) or two (7.2 in) journal columns wide.

    Parameters
    ----------
    columns : int
        1 or 2.
    height : float
        Height in inches.
    """
    if columns not in (1, 2):
        raise ValueError(f"columns: {columns} is not allowed; allowed: 1, 2")
    return (ONE_COLUMN if columns == 1 else TWO_COLUMN, height)


def suptitle(fig, text: str, columns: int = 2) -> None:
    """A figure title, left-aligned and wrapped to the width of one or two journal columns.

    Parameters
    ----------
    fig : matplotlib.figure.Figure or SubFigure
        Where the title goes.
    text : str
        The title (plain text or mathtext).
    columns : int
        1 or 2: the width it is wrapped to.
    """
    import textwrap

    width = 60 if columns == 1 else 125
    fig.suptitle("\n".join(textwrap.fill(line, width) for line in text.splitlines()), x=0.01, ha="left")


def legend_below(fig, axes, ncol: int) -> None:
    """One legend for ``axes`` below ``fig`` (a Figure or SubFigure drawn with constrained layout), each
    label once, in the order first drawn; none when nothing is labelled.

    Parameters
    ----------
    fig : matplotlib.figure.Figure or SubFigure
        Where the legend goes.
    axes : iterable of Axes
        The axes whose labelled artists it lists.
    ncol : int
        Columns of the legend.
    """
    seen: dict = {}
    for ax in axes:
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            seen.setdefault(label, handle)
    if seen:
        fig.legend(list(seen.values()), list(seen), loc="outside lower center", ncol=ncol, frameon=False)


def pyplot():
    """matplotlib.pyplot on the non-interactive Agg backend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


@contextmanager
def journal() -> Iterator[None]:
    """Draw and save inside this context: matplotlib's settings are :data:`RC` in it, restored after."""
    import matplotlib

    with matplotlib.rc_context(RC):
        yield


def save(fig, out: Path, stem: str, formats: Sequence[str] = ("png", "pdf")) -> list[Path]:
    """``<out>/<stem>.<ext>`` for each format, each written atomically (PNG at :data:`PNG_DPI`); call
    inside :func:`journal` so the PDF embeds TrueType fonts.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure (not closed here).
    out : Path
        Directory for the files.
    stem : str
        The files' name without its extension.
    formats : sequence of str
        File formats (extensions) to write.
    """
    from dpexp.io.atomic import atomic_write

    return [atomic_write(Path(out) / f"{stem}.{ext}",
                         lambda tmp, ext=ext: fig.savefig(tmp, format=ext, dpi=PNG_DPI))
            for ext in formats]


def fresh(files: list[Path], inputs: list[Path]) -> bool:
    """True if every file exists and is newer than every input and than this module (make's rule)."""
    newest = max([Path(__file__).stat().st_mtime, *(Path(p).stat().st_mtime for p in inputs)])
    return all(f.is_file() and f.stat().st_mtime > newest for f in files)


def write_png_pdf(out: Path, stem: str, draw: Callable[[], object], inputs: list[Path], source: str | Path
                  ) -> list[Path]:
    """<stem>.png and <stem>.pdf in ``out``, of the figure ``draw()`` returns; not redrawn when fresh.

    Parameters
    ----------
    out : Path
        Directory for the files.
    stem : str
        The files' name without its extension (``fig_observer``).
    draw : callable
        Returns the matplotlib figure; called inside :func:`journal` only when the files are to be
        (re)drawn, closed after saving.
    inputs : list of Path
        The run files drawn; when given and every file is newer than them, than ``source`` and than this
        module, nothing is redrawn.
    source : str or Path
        The module that draws the figure (its ``__file__``): an edit of it redraws.
    """
    files = [Path(out) / f"{stem}.{ext}" for ext in ("png", "pdf")]
    if inputs and fresh(files, [Path(source), *inputs]):
        return files
    with journal():
        fig = draw()
        try:
            return save(fig, out, stem)
        finally:
            pyplot().close(fig)
