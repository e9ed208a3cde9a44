"""Bands over seeds for the figures: the mean and standard deviation, sample by sample, of every panel's
series (:func:`dpexp.apps.report.figures.series`) over a law's Monte Carlo runs, in display units.

The runs are read one at a time (each run file's signals, then dropped) and their series stacked, so
memory is a few series per seed, not whole runs. Runs whose time grid differs from the first one's
(another horizon or log interval) or whose status is not ``ok`` are left out.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

Band = dict[str, tuple[np.ndarray, np.ndarray]]  # panel key -> (mean (3, N), std (3, N))


def band(paths: list[Path]) -> tuple[Band, int]:
    """The per-panel mean and sample std (ddof 1; 0 for one run) over the runs ``paths``, and how
    many runs went in.

    Parameters
    ----------
    paths : list of Path
        The run.h5 files of one law and example, one per seed.
    """
    from dpexp.apps.report.figures import PANELS, series
    from dpexp.io.store import RunFileError, load_run

    stacks: dict[str, list[np.ndarray]] = {key: [] for key in PANELS}
    time = None
    for path in paths:
        try:
            run = load_run(path)
        except RunFileError:
            continue
        t = run.signals["time"]
        if run.status != "ok" or (time is not None and (t.shape != time.shape or not np.allclose(t, time))):
            continue
        time = t if time is None else time
        for key in PANELS:
            stacks[key].append(np.stack([s[0] for s in series(key, run)]))
    n = len(stacks[PANELS[0]])
    if n == 0:
        return {}, 0
    out = {}
    for key, stack in stacks.items():
        arr = np.stack(stack)  # (seeds, 3, N)
        out[key] = (arr.mean(axis=0), arr.std(axis=0, ddof=1) if n > 1 else np.zeros(arr.shape[1:]))
    return out, n


def bands(jobs: list, example: int) -> tuple[dict[str, Band], int]:
    """Per law (``proposed``, ``baseline``), the :func:`band` of its Monte Carlo runs on ``example``, and
    the smallest number of runs that went into one of them.

    Parameters
    ----------
    jobs : list of Job
        The Monte Carlo jobs (:func:`dpexp.apps.report.montecarlo.plan`).
    example : int
        1 or 2.
    """
    out, counts = {}, []
    for law in ("proposed", "baseline"):
        key = f"{law}_example{example}"
        out[law], n = band([j.path for j in sorted(jobs, key=lambda j: j.seed) if j.case.key == key])
        counts.append(n)
    return out, min(counts)


def stamp(out: Path, name: str, inputs: list[Path], note: str = "") -> Path:
    """``<out>/.<name>.inputs``: the list of a figure's input files (and ``note``), rewritten (atomically)
    only when it changes, so a figure drawn from other runs (another seed count) is newer than its files
    and is redrawn (:func:`dpexp.apps.report.style.write_png_pdf`'s make rule).

    Parameters
    ----------
    out : Path
        The report directory.
    name : str
        The figure's stem (``fig1``).
    inputs : list of Path
        The run files the figure draws.
    note : str
        Anything else the figure depends on (the band's seed count).
    """
    from dpexp.io.atomic import atomic_write

    path = Path(out) / f".{name}.inputs"
    text = "\n".join([note, *(str(p) for p in inputs)]) + "\n"
    if not path.is_file() or path.read_text() != text:
        atomic_write(path, lambda tmp: Path(tmp).write_text(text))
    return path
