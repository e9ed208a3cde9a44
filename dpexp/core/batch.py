"""Many runs: lockstep batches of points integrated together, block by block, in one compiled call, on
parallel threads.

Points that share a structure (the same loop module, i.e. the same components, and the same number of
steps, logging interval, step and divergence limits: :func:`batch_key`) are integrated by the loop's
``run_points`` (dpexp.core.loop): each block of BLOCK steps advances every active point in turn
through ``run_block``, the single run's own compiled code, so every number a point gives is the single
run's bit for bit (tests/test_batch.py). A point that diverges is masked and skipped in the later blocks;
a batch whose points have all diverged stops.

Why block by block and not step by step: one step of the full physics is throughput work (the wave sum
over its components is already SIMD over components), and a point's workspace (about 30 kB with
waves) stays in the core's cache for a whole block, which interleaving the steps of many points would
evict. What the batch saves is the Python between blocks and between points (one call per block for
the whole batch, the noise of the batch's distinct seeds drawn once per block): beside a point's
compiled step and its files that measures as nothing beyond the noise on 2 cores (README,
Performance).

``sim.batch`` sets the points per batch (``off``: every point alone, dpexp.core.engine.integrate).
:func:`integrate_iter` runs the batches of any number of problems on threads (the compiled loop
releases the GIL), yielding the trajectories in order while the threads go on.
"""

from __future__ import annotations

import contextlib
import os
import threading
from collections import deque
from collections.abc import Iterable, Iterator, Sequence
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from numba.typed import List

from dpexp.core.engine import BLOCK, Trajectory, component_arguments, integrate, noise_streams, workspace
from dpexp.core.loop import STATUS_OK
from dpexp.core.signals import named
from dpexp.numerics.layout import ACC

AHEAD = 4  # runs per thread submitted ahead of the one a caller of integrate_iter waits for
AHEAD_BATCHES = 2  # lockstep batches per thread likewise (each holds its points' whole logs)


def batch_key(problem) -> tuple:
    """What the points of one lockstep batch must share: the compiled loop, the steps, the logging
    interval, the step and the divergence limits, and whether the law sees the held sensor output."""
    p = problem
    return (p.loop.__name__, p.n_steps, p.log_every, p.dt, p.max_pos, p.max_vel, p.sensor.continuous)


def _arguments(p, n_log: int) -> tuple:
    """One point's arguments of ``run_block`` (in the order ``run_points`` unpacks them), with its own
    state, workspaces and whole-run logs."""
    work, wstate, wphase = workspace(p)
    sens, loads, act, obs = component_arguments(p)
    return (p.x0.copy(), p.sensor.z0.copy(), ACC.zeros(), np.full((n_log, p.log_size), np.nan),
            np.full((n_log, p.law.x0.shape[0]), np.nan), work, wstate, wphase, p.plant, sens, p.law.params,
            p.law.wlog, loads, act, obs, p.eta_d, p.band)


def _draws(streams: list, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The next ``n`` (sensor, bias) standard normal draws of each seed's generators, stacked (read-only:
    the single run's noise type, so both paths call one compiled ``run_block``)."""
    noise_s = np.stack([rng_s.standard_normal((n, 3)) for rng_s, _ in streams])
    noise_b = np.stack([rng_b.standard_normal((n, 3)) for _, rng_b in streams])
    noise_s.flags.writeable = noise_b.flags.writeable = False
    return noise_s, noise_b


def integrate_batch(problems: Sequence) -> list[Trajectory]:
    """Integrate problems of one :func:`batch_key` together; the trajectories are in the order given
    and equal to ``[engine.integrate(p) for p in problems]`` bit for bit.

    A generator fills its output sequentially, so the draws of each seed made block by block here are
    the ones the single run draws at once (dpexp.core.engine.noise_blocks); points that share a seed
    share its draws.
    """
    if not problems:
        return []
    p0 = problems[0]
    key = batch_key(p0)
    if any(batch_key(p) != key for p in problems):
        raise ValueError("integrate_batch: the problems do not share one structure (batch_key)")
    n_log = p0.n_steps // p0.log_every + 1
    seeds: dict[int, int] = {}
    noise_of = np.array([seeds.setdefault(p.seed, len(seeds)) for p in problems], dtype=np.int64)
    streams = [noise_streams(seed)[:2] for seed in seeds]
    points = List()
    for p in problems:
        points.append(_arguments(p, n_log))
    n = len(problems)
    active, status, done = np.ones(n, np.bool_), np.zeros(n, np.int64), np.zeros(n, np.int64)
    for k0 in range(0, p0.n_steps, BLOCK):
        k1 = min(k0 + BLOCK, p0.n_steps)
        noise_s, noise_b = _draws(streams, k1 - k0)
        p0.loop.run_points(k0, k1, p0.n_steps, p0.log_every, 0, p0.dt, points, noise_s, noise_b, noise_of,
                           active, status, done, p0.max_pos, p0.max_vel)
        if not active.any():
            break
    held = [points[i] for i in range(n)]  # Python references to each point's arrays
    del points
    out = []
    for i, p in enumerate(problems):  # each point's log freed once its signals are cut from it
        out.append(_trajectory(p, held[i], int(status[i]), int(done[i]), n_log))
        held[i] = None
    return out


def _trajectory(p, args: tuple, status: int, done: int, n_log: int) -> Trajectory:
    """A point's Trajectory from its arguments after the batch (as dpexp.core.engine.integrate makes
    it)."""
    x, acc, log, log_state = args[0], args[2], args[3], args[4]
    rows = min((done - 1) // p.log_every + 1, n_log)
    time = np.arange(rows) * p.log_every * p.dt
    return Trajectory(named(p, time, log[:rows], log_state[:rows]),
                      "ok" if status == STATUS_OK else "diverged", min(done, p.n_steps), acc, x)


def integrate_unit(unit: Sequence) -> list[Trajectory]:
    """The trajectories of one unit of :func:`batches`: a lone problem alone (engine.integrate), more
    together (:func:`integrate_batch`)."""
    return [integrate(unit[0])] if len(unit) == 1 else integrate_batch(unit)


def batches(problems: Iterable, workers: int = 1) -> Iterator[list]:
    """The problems, in order, cut into units: runs of consecutive problems of one :func:`batch_key`
    and one ``batch`` size, each of at most that many (``batch`` 0: a unit each). The last unit of
    such a run (cut by a change of structure or by the end) is split into up to ``workers`` about
    equal units, so a small grid still keeps every thread busy; a full unit is therefore handed on
    only once the next problem shows that it is not the last."""
    unit: list = []
    full: list = []
    for prob in problems:
        if full:
            yield full
            full = []
        if unit and (batch_key(prob) != batch_key(unit[0]) or prob.batch != unit[0].batch):
            yield from _split(unit, workers)
            unit = []
        unit.append(prob)
        if len(unit) >= max(prob.batch, 1):
            full, unit = unit, []
    yield from _split(full or unit, workers)


def _split(unit: list, workers: int) -> Iterator[list]:
    """``unit`` in up to ``workers`` contiguous, about equal parts (none if it is empty)."""
    parts = min(workers, len(unit))
    for i in range(parts):
        part = unit[i * len(unit) // parts:(i + 1) * len(unit) // parts]
        if part:
            yield part


def _taken(trajectories: list) -> Iterator[Trajectory]:
    """The trajectories of a unit, each dropped from the list as it is yielded (a batch's memory goes
    as its runs are written)."""
    trajectories.reverse()
    while trajectories:
        yield trajectories.pop()


def integrate_many(problems: Sequence, workers: int | None = None) -> list[Trajectory]:
    """Integrate independent problems in parallel threads; the results are in the order given
    (``list(integrate_iter(problems, workers))``)."""
    return list(integrate_iter(problems, workers))


def _yield_to_caller() -> None:
    """Lower this worker thread's scheduling priority a little (Linux: per-thread nice), so the
    caller's thread, which writes each finished run's files, runs as soon as it has work and no
    backlog of writes is left when the integrations end."""
    with contextlib.suppress(AttributeError, OSError):
        os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), 5)


def integrate_iter(problems: Iterable, workers: int | None = None) -> Iterator[Trajectory]:
    """Integrate independent problems in parallel threads, yielding each trajectory in order as soon as
    its unit is done, while the threads go on with the next ones (so a caller can write files meanwhile).

    Consecutive problems of one structure are integrated in lockstep batches of up to their ``batch``
    points (sim.batch; :func:`batches`), one unit per thread at a time; a problem with ``batch`` 0
    (``off``) runs alone. ``run_block`` is compiled with ``nogil=True``, so threads run the compiled
    loops on all cores in one process; each run draws its own noise from its own seed, so every
    trajectory is bit-identical to ``engine.integrate(problem)`` whatever the number of workers or the
    batch size. At most AHEAD lone runs or AHEAD_BATCHES batches per thread are in flight or done but not
    yet taken, so memory stays bounded for any number of problems.

    Parameters
    ----------
    problems : iterable of Problem
        The runs, e.g. the gain points of one ship and sea (taken lazily).
    workers : int, optional
        Number of threads (default: the CPUs this process may use).
    """
    if workers is None:
        workers = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
    workers = max(1, int(workers))
    if workers == 1:
        for unit in batches(problems, 1):
            yield from _taken(integrate_unit(unit))
        return
    with ThreadPoolExecutor(max_workers=workers, thread_name_prefix="dpexp-integrate",
                            initializer=_yield_to_caller) as pool:
        pending: deque = deque()
        try:
            for unit in batches(problems, workers):
                pending.append(pool.submit(integrate_unit, unit))
                if len(pending) >= (AHEAD if len(unit) == 1 else AHEAD_BATCHES) * workers:
                    yield from _taken(pending.popleft().result())
            while pending:
                yield from _taken(pending.popleft().result())
        except BaseException:  # Ctrl-C or a failed caller: only the runs already integrating finish
            pool.shutdown(wait=False, cancel_futures=True)
            raise
