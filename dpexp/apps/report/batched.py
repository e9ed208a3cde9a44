"""The report's runs through the batched grid path: their loops compiled first in parallel processes
(dpexp.apps.precompile.warm), then parallel threads of ``dpexp.apps.batch.run_many``
(dpexp.core.batch.integrate_iter), each run's run.h5 and metrics.json written atomically while the
threads integrate the next ones, each run directory locked while its run is made."""

from __future__ import annotations

import sys


def run_jobs(jobs: list, progress: bool = False, workers: int | None = None) -> list[str]:
    """Simulate ``jobs`` (:class:`dpexp.apps.report.cases.Job`) in parallel and write their files.

    Parameters
    ----------
    jobs : list of Job
        The runs to make; each job's ``config`` (its composed DictConfig) is run, or its overrides composed
        again when it has none.
    progress : bool
        A tqdm bar over the runs.
    workers : int or None
        Threads (None: dpexp.core.engine's default, one per core).

    Returns
    -------
    list of str
        The one-line errors of runs that failed (each also said on stderr); the report reads their files
        next and runs a missing one again on its own (:func:`dpexp.apps.report.main._load`), which raises.
    """
    from omegaconf import OmegaConf
    from tqdm import tqdm

    from dpexp.apps.api import compose
    from dpexp.apps.batch import run_many
    from dpexp.apps.precompile import warm

    configs = [job.config if job.config is not None else compose(job.overrides) for job in jobs]
    warm(OmegaConf.to_container(c, resolve=True) for c in configs)  # the loops compiled side by side
    points = ((cfg, job.path.parent, list(job.overrides), job.resolved) for cfg, job in zip(configs, jobs,
                                                                                               strict=True))
    errors = []
    with tqdm(total=len(jobs), desc="dpexp report: runs", unit="run", disable=not progress) as bar:
        for done in run_many(points, workers):
            if done.error:
                errors.append(done.error)
                print(f"dpexp report: {jobs[done.index].case.key} (seed {jobs[done.index].seed}): "
                      f"{done.error}", file=sys.stderr)
            bar.update(1)
    return errors
