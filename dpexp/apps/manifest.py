"""The manifest ``sweep.json`` of a multirun's sweep directory (the overrides of every job, in job
order): its name and its reader. :func:`dpexp.apps.sweepdir.prepare` writes it;
:func:`dpexp.apps.sweep.collect` reads how many jobs the current definition has.
"""

from __future__ import annotations

import json
from pathlib import Path

MANIFEST = "sweep.json"


def _old_jobs(directory: Path) -> list[list[str]] | None:
    try:
        data = json.loads((directory / MANIFEST).read_text())
        return [list(map(str, job)) for job in data["jobs"]]
    except (OSError, ValueError, KeyError, TypeError):
        return None


def job_count(directory: Path) -> int | None:
    """The number of jobs of the sweep in ``directory`` per its manifest (None without one)."""
    jobs = _old_jobs(directory)
    return None if jobs is None else len(jobs)
