"""The simulation engine: integrate one problem, with the run's noise and scratch (many problems on
threads, in lockstep batches: dpexp.core.batch).

The compiled loop itself is :mod:`dpexp.core.loop` (numba, ``cache=True``); :mod:`dpexp.core.reference` is a
plain numpy implementation of the same loop that tests compare against.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from functools import lru_cache
from typing import NamedTuple

import numpy as np

from dpexp.core.loop import STATUS_OK
from dpexp.core.signals import named
from dpexp.numerics import compile_notice
from dpexp.numerics.layout import ACC, HEADING, PHASORS, SCRATCH, WAVE_ROWS, WAVE_SC, WAVE_SUMS, WORK

compile_notice.install()  # one line on stderr when this process compiles the kernels (not when cached)

BLOCK = 4096  # steps per compiled call (a run over NOISE_CACHE_STEPS also draws its noise per block)


class Trajectory(NamedTuple):
    """What one integration returns: the named signals (dpexp.core.signals.named: run-file names ->
    arrays, rows up to the last healthy sample), status, steps done, accumulators and the final state."""

    signals: dict
    status: str
    steps: int
    acc: np.ndarray  # dpexp.numerics.layout.ACC
    x: np.ndarray  # final state, dpexp.numerics.layout.STATE

    @property
    def time(self) -> np.ndarray:
        return self.signals["time"]


def noise_streams(seed: int) -> tuple[np.random.Generator, np.random.Generator, np.random.Generator]:
    """Independent generators for sensor noise, bias noise and the wave draw, from sim.seed."""
    seqs = np.random.SeedSequence(seed).spawn(3)
    return tuple(np.random.default_rng(s) for s in seqs)


NOISE_CACHE_STEPS = 100_000  # runs up to this many steps keep their noise (2 x 2.4 MB) for reuse


def noise_blocks(seed: int, n_steps: int) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """The standard normal draws (sensor, bias) of each block of BLOCK steps, in order.

    A generator fills its output sequentially, so drawing per block or all at once gives the same
    numbers. Runs of up to NOISE_CACHE_STEPS steps take them from :func:`run_noise`, cached: the points
    of a gain grid share sim.seed and hence their noise. Longer runs draw per block (flat memory).
    """
    if n_steps <= NOISE_CACHE_STEPS:
        noise_s, noise_b = run_noise(seed, n_steps)
        for k0 in range(0, n_steps, BLOCK):
            yield noise_s[k0:k0 + BLOCK], noise_b[k0:k0 + BLOCK]
        return
    rng_s, rng_b, _ = noise_streams(seed)
    for k0 in range(0, n_steps, BLOCK):
        k1 = min(k0 + BLOCK, n_steps)
        yield _readonly(rng_s.standard_normal((k1 - k0, 3))), _readonly(rng_b.standard_normal((k1 - k0, 3)))


@lru_cache(maxsize=4)
def run_noise(seed: int, n_steps: int) -> tuple[np.ndarray, np.ndarray]:
    """All the (sensor, bias) standard normal draws of a run (read-only; cached)."""
    rng_s, rng_b, _ = noise_streams(seed)
    return _readonly(rng_s.standard_normal((n_steps, 3))), _readonly(rng_b.standard_normal((n_steps, 3)))


def _readonly(a: np.ndarray) -> np.ndarray:
    """``a`` marked read-only: cached noise is shared, and both noise paths give run_block one type
    (numba compiles a separate loop for read-only and writable arrays)."""
    a.flags.writeable = False
    return a


def workspace(problem) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The scratch arrays of one run (dpexp.numerics.layout): rows WORK of a common width, and the wave state
    (rows WAVE_ROWS, K) and phasors (rows PHASORS, K)."""
    p = problem
    width = max(p.x0.shape[0], SCRATCH.size(loads=3 * len(p.loads.names)), p.law.work_size,
                p.loads.work_size, p.builtin.work_size, p.actuator.work_size, p.observer.work_size,
                WAVE_SUMS.size(),
                WAVE_SC.size(), HEADING.size(), p.sensor.work_size)
    k = p.plant.w_omega.shape[0]
    return np.zeros((WORK.size(), width)), np.zeros((WAVE_ROWS.size(), k)), np.zeros((PHASORS.size(), k))


def component_arguments(p) -> tuple[tuple, tuple, tuple, tuple]:
    """The arguments ``sens``, ``loads``, ``act``, ``obs`` of ``run_block`` for the problem ``p`` (see its
    docstring in dpexp.core.loop)."""
    return ((p.sensor.params, not p.sensor.continuous), (p.loads.params, p.loads.index, p.loads.wlog),
            (p.actuator.params, p.actuator.wlog, np.array([p.actuator.x0.size], dtype=np.int64)),
            (p.observer.params, p.observer.index, p.observer.wlog))


Sink = Callable[[dict], None]  # the named signals of a block's samples


def integrate(problem, progress: Callable[[int], None] | None = None, sink: Sink | None = None) -> Trajectory:
    """Run the closed loop of ``problem`` (a dpexp.core.problem.Problem) to its end or to a divergence.

    Parameters
    ----------
    problem : Problem
        The numeric problem.
    progress : callable, optional
        Called with the number of steps done after each block (for a progress bar).
    sink : callable, optional
        Streams the log: called after each block with the named signals of the block's samples
        (views of a buffer reused for the next block), so memory stays bounded whatever the duration;
        the returned Trajectory then holds no samples.
    """
    p, law = problem, problem.law
    n_log = p.n_steps // p.log_every + 1
    rows_held = n_log if sink is None else min(n_log, BLOCK // p.log_every + 2)
    log = np.full((rows_held, p.log_size), np.nan)
    log_state = np.full((rows_held, law.x0.shape[0]), np.nan)
    x, z, acc = p.x0.copy(), p.sensor.z0.copy(), ACC.zeros()
    sens, loads, act, obs = component_arguments(p)
    work, wstate, wphase = workspace(p)
    run_block = p.loop.run_block
    status, done, row0 = STATUS_OK, 0, 0
    for k0, (noise_s, noise_b) in zip(range(0, p.n_steps, BLOCK), noise_blocks(p.seed, p.n_steps),
                                      strict=True):
        k1 = min(k0 + BLOCK, p.n_steps)
        if sink is not None:
            row0 = -(-k0 // p.log_every)  # the block's first sample
        status, done = run_block(k0, k1, p.n_steps, p.log_every, row0, p.dt, x, z, acc, noise_s, noise_b,
                                 log, log_state, work, wstate, wphase, p.plant, sens, law.params, law.wlog,
                                 loads, act, obs, p.eta_d, p.band, p.max_pos, p.max_vel)
        if sink is not None:
            r1 = min((done - 1) // p.log_every + 1, n_log)
            sink(named(p, np.arange(row0, r1) * p.log_every * p.dt, log[:r1 - row0], log_state[:r1 - row0]))
        if progress is not None:
            progress(min(done, p.n_steps))
        if status != STATUS_OK:
            break
    rows = 0 if sink is not None else min((done - 1) // p.log_every + 1, n_log)
    time = np.arange(rows) * p.log_every * p.dt
    return Trajectory(named(p, time, log[:rows], log_state[:rows]),
                      "ok" if status == STATUS_OK else "diverged", min(done, p.n_steps), acc, x)
