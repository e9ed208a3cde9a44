"""Many runs through parallel threads (the points of a batched grid): each run's files written while
the threads integrate the next ones, each run directory locked while its run is made."""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable
from contextlib import ExitStack
from pathlib import Path
from typing import NamedTuple

from omegaconf import DictConfig

from dpexp.apps.runner import finish, prepare, write_result
from dpexp.config.validation import validate
from dpexp.core.batch import integrate_iter
from dpexp.io.atomic import LOCK, locked
from dpexp.io.faults import record_failure
from dpexp.io.store import config_text


class Done(NamedTuple):
    """One point of :func:`run_many`: its status and metrics, whether an existing run was reused, and
    the one-line error of a failed one ("" otherwise)."""

    index: int
    status: str
    metrics: dict
    reused: bool = False
    error: str = ""


def run_many(points: Iterable[tuple[DictConfig | dict, Path, list[str], str | None]],
             workers: int | None = None, reuse=None):
    """Simulate (config, run_dir, overrides, resolved) points in parallel threads and write each run's
    files; ``resolved`` is the config's text (dpexp.io.store.config_text) when the caller has it already,
    else None. Yields a :class:`Done` per point as it is written. Points are validated and prepared as
    the threads need them, and one run's files are written while the threads integrate the next ones
    (dpexp.core.batch.integrate_iter), so any number of points streams through bounded memory.

    Each run directory is locked (dpexp.io.atomic.locked on ``run_dir/.lock``) from before its point is
    prepared until its files are written, so two processes never write one run. With ``reuse``
    ((run_dir, resolved) -> (status, metrics) or None), a point found finished once its lock is held
    (another process made it meanwhile) is yielded as reused, not run again. A point whose files
    cannot be written is recorded failed (dpexp.io.faults.record_failure) and the others go on.
    """
    queue: deque = deque()
    found: deque = deque()

    def problems():
        for i, (cfg, run_dir, overrides, resolved) in enumerate(points):
            lock = ExitStack()
            try:
                lock.enter_context(locked(run_dir / LOCK))
            except OSError as err:  # the run directory cannot be written at all
                found.append(Done(i, "failed", {}, False, record_failure(run_dir, overrides, err)))
                continue
            text = config_text(cfg) if resolved is None else resolved
            old = reuse(run_dir, text) if reuse is not None else None
            if old is not None:
                lock.close()
                found.append(Done(i, old[0], old[1], True))
                continue
            queue.append((i, text, run_dir, overrides, lock, *prepare(validate(cfg))))
            yield queue[-1][-1]

    try:
        for traj in integrate_iter(problems(), workers):
            yield from _drain(found)
            i, resolved, run_dir, overrides, lock, eff, prob = queue.popleft()
            with lock:
                try:
                    result = finish(eff, prob, traj, resolved, overrides)
                    write_result(run_dir, result, eff.store.compression)
                except Exception as err:  # noqa: BLE001 - one failed point never stops the others
                    yield Done(i, "failed", {}, False, record_failure(run_dir, overrides, err))
                    continue
            yield Done(i, result.status, result.metrics)
        yield from _drain(found)
    finally:
        while queue:
            queue.popleft()[4].close()


def _drain(found: deque):
    while found:
        yield found.popleft()
