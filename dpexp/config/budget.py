"""Resource bounds: the peak memory and disk use of a run, grid or multirun, estimated from its config
before anything starts, and refused when they cannot fit on this machine.

The estimate counts what grows with the config: the log (samples x columns, the law's state included), the
run's
cached noise, the wave field's heading tables (components x headings), the points of a grid in flight at
once, and every run file of a sweep. A single ``dpexp run`` streams a long log to its file in blocks
(:mod:`dpexp.apps.stream`), so its memory stays bounded whatever the duration; the in-memory API and the
points of a grid hold their whole log.
"""

from __future__ import annotations

import os
import shutil
from dataclasses import dataclass
from pathlib import Path

from dpexp.config.checks import batch_size
from dpexp.config.components import log_columns
from dpexp.config.schema import Config
from dpexp.config.validation import ConfigError
from dpexp.numerics.layout import LOG

BASE_MEMORY = 400 * 2**20  # bytes: Python, numpy, numba, Hydra and the compiled loop (bench: ~240 MiB peak)
LOG_COLUMNS = LOG.fixed  # the engine's log columns besides the law's own (dpexp.numerics.layout.LOG)
TABLE_BYTES = 32 * 8  # bytes per (component, heading): the wave tables and their interpolation rows
NOISE_CACHE_STEPS = 100_000  # dpexp.core.engine.NOISE_CACHE_STEPS: shorter runs keep all their noise
BLOCK = 4096  # dpexp.core.engine.BLOCK: steps per compiled call, whose samples a streamed run holds
STREAM_BYTES = 64 * 2**20  # a single run's log above this is streamed to its file in blocks
IN_FLIGHT = 4  # dpexp.core.batch.AHEAD: grid runs per thread in flight at once
BATCHES_IN_FLIGHT = 2  # dpexp.core.batch.AHEAD_BATCHES: lockstep batches per thread likewise
MEMORY_SHARE = 0.8  # of the memory available now that a job may plan to use


@dataclass(frozen=True)
class Estimate:
    """Peak bytes of memory of one job, bytes written to disk, and the config key that drives each."""

    memory: float
    memory_key: str
    disk: float
    disk_key: str


def log_bytes(cfg: Config) -> tuple[int, float]:
    """(samples, bytes) of one run's log: every logged signal, the law's own (its logged work entries and
    its state, e.g. the network weights) included, float64."""
    sim = cfg.sim
    steps = sim.duration / sim.dt
    rows = int(min(steps / round(sim.log_dt / sim.dt), 2.0**62)) + 1
    return rows, float(rows) * (LOG_COLUMNS + log_columns(cfg) + 1) * 8  # + 1: the time


def streams(cfg: Config) -> bool:
    """Whether a single run of ``cfg`` streams its log to the file in blocks."""
    return log_bytes(cfg)[1] > STREAM_BYTES


def estimate(cfg: Config, points: int = 1, threads: int | None = None, streamed: bool = False) -> Estimate:
    """Peak memory and disk of one job of ``cfg`` with ``points`` grid points on ``threads`` threads;
    ``streamed`` for a single run written by :mod:`dpexp.apps.stream`."""
    threads = threads or _cpus()
    rows, log = log_bytes(cfg)
    steps = cfg.sim.duration / cfg.sim.dt
    noise = 48.0 * steps if steps <= NOISE_CACHE_STEPS else 0.0
    w = cfg.sea.waves
    tables = float(w.n_freq * w.n_dir) * (360.0 / w.heading_step + 1) * TABLE_BYTES if w.enabled else 0.0
    held = 2.0 * log  # the engine's log and the named signals cut from it
    if points == 1 and streamed and log > STREAM_BYTES:  # one block's samples (dpexp.core.engine.integrate)
        held = 2.0 * log * min(1.0, (BLOCK // round(cfg.sim.log_dt / cfg.sim.dt) + 2) / rows)
    batch = batch_size(cfg.sim.batch, log)
    # lone runs, or lockstep batches (sim.batch points each, one more being taken by the caller)
    lone = IN_FLIGHT * threads + 1
    in_flight = min(points, lone if batch <= 1 else (BATCHES_IN_FLIGHT * threads + 1) * batch)
    parts = {"sim.duration or sim.log_dt": in_flight * (held + noise),
             "sea.waves.heading_step or sea.waves.n_freq, n_dir": tables}
    key = max(parts, key=parts.get)
    memory = BASE_MEMORY + sum(parts.values())
    if points > 1 and in_flight * held > tables:
        key = "the grid's size, sim.duration or sim.log_dt"
    # the raw size, whatever store.compression: the writer reserves it before writing (h5writer.reserve),
    # and logged noisy signals stay raw (dpexp.io.h5writer.Filters.applies)
    disk = points * (log + 64 * 2**10)
    return Estimate(memory, key, disk, "sim.duration or sim.log_dt" if points == 1 else "the grid's size")


def _cpus() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def available_memory() -> float:
    """Bytes of memory available now (MemAvailable of /proc/meminfo; else physical memory)."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024
    except OSError:
        pass
    return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))


def free_disk(path: str | Path) -> float:
    """Free bytes on the file system that holds ``path`` (or its nearest existing parent)."""
    p = Path(path).expanduser().absolute()
    while not p.exists() and p != p.parent:
        p = p.parent
    try:
        return float(shutil.disk_usage(p).free)
    except OSError:
        return float("inf")


def _size(n: float) -> str:
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if n < 1024 or unit == "PiB":
            return f"{n:.3g} {unit}"
        n /= 1024
    return f"{n:.3g} PiB"


def check_resources(jobs: list[tuple[Config, int]], streamed: bool = True) -> None:
    """Refuse jobs that cannot fit: the largest job's peak memory against the memory available, the
    whole sweep's files against the free disk under ``paths.runs``.

    Parameters
    ----------
    jobs : list of (Config, int)
        Every job's validated config and its number of grid points (1 for a plain run).
    streamed : bool
        Whether single runs stream their log to their files (``dpexp run``; not the in-memory API).

    Raises
    ------
    ConfigError
        One line with the estimate, what is available and the key to change.
    """
    if not jobs:
        return
    estimates = [estimate(cfg, n, streamed=streamed) for cfg, n in jobs]
    worst = max(estimates, key=lambda e: e.memory)
    avail = available_memory()
    if worst.memory > MEMORY_SHARE * avail:
        raise ConfigError(f"{worst.memory_key}: a job needs about {_size(worst.memory)} of memory, more than "
                          f"{MEMORY_SHARE:.0%} of the {_size(avail)} available; lower it")
    disk = sum(e.disk for e in estimates)
    free = free_disk(jobs[0][0].paths.runs)
    if disk > free:
        key = estimates[0].disk_key if len(jobs) == 1 else "the number of jobs"
        raise ConfigError(f"{key}: the runs write about {_size(disk)} under paths.runs = "
                          f"'{jobs[0][0].paths.runs}', which has {_size(free)} free; lower it or choose "
                          "another paths.runs")
