"""The compiled loops of a batch of runs, compiled side by side in processes before the batch starts.

A batch of many kinds of run (the report: three laws, with and without the observer, ideal actuators and
thrusters, the unknowns' variants) needs one compiled loop per set of components
(dpexp.core.wiring.loop_for). numba compiles under one lock per process, so the threads of
dpexp.apps.batch.run_many compile those loops one after the other: on a machine with an empty cache
that is minutes of one busy core. :func:`warm` finds the distinct loops among the configs and has each
compiled by a short run in a pool of processes, one per core; they write numba's on-disk cache, from
which the batch then loads them. With a warm cache each process only loads them (a few seconds of start-up).
"""

from __future__ import annotations

import os
from collections.abc import Iterable

WARM_STEPS = 8  # steps of a warm-up run: enough to call every kernel of the loop once


def _leaves(node, prefix: str = "") -> Iterable[tuple[str, object]]:
    """The non-numeric leaves (names, choices, flags, None) of a config: what can choose a component."""
    if isinstance(node, dict):
        for key, value in node.items():
            yield from _leaves(value, f"{prefix}.{key}" if prefix else str(key))
    elif isinstance(node, list):
        for i, value in enumerate(node):
            yield from _leaves(value, f"{prefix}[{i}]")
    elif node is None or isinstance(node, str | bool):
        yield prefix, node


def structure(cfg: dict) -> tuple:
    """A key that equal component sets share (numbers never change a loop; some names do not either,
    so two keys may still share a loop): the non-numeric leaves of the config but its ``sim``, ``paths``
    and ``store`` groups."""
    return tuple((k, v) for k, v in _leaves(cfg) if k.split(".")[0] not in ("sim", "paths", "store"))


def distinct_loops(configs: Iterable[dict]) -> list[dict]:
    """One config per distinct compiled loop (dpexp.core.problem.Problem.loop) that is not compiled yet
    (:func:`cached`), shortened to :data:`WARM_STEPS` steps; configs that fail validation are left to the
    batch to report."""
    from dpexp.apps.runner import prepare
    from dpexp.config.validation import validate

    by_key: dict[tuple, dict] = {}
    for cfg in configs:
        by_key.setdefault(structure(cfg), cfg)
    loops: dict[str, dict] = {}
    for cfg in by_key.values():
        try:
            _, prob = prepare(validate(cfg))
        except Exception:  # noqa: BLE001 - a bad config is the batch's to report, not the warm-up's
            continue
        if not cached(prob.loop, prob.batch > 1):
            sim = {**cfg["sim"], "duration": WARM_STEPS * cfg["sim"]["dt"], "log_dt": cfg["sim"]["dt"],
                   "batch": 2 if prob.batch > 1 else "off"}  # batched as the real runs will be
            loops.setdefault(prob.loop.__name__, {**cfg, "sim": sim})
    return list(loops.values())


def cached(loop, batched: bool = False) -> bool:
    """True if ``loop``'s run_block, and with ``batched`` its run_points (the lockstep batches',
    dpexp.core.batch), are compiled in this process or in numba's on-disk cache for their current
    sources (an index with entries under the stamp dpexp.numerics.jitcache gives it)."""
    kernels = (loop.run_block, loop.run_points) if batched else (loop.run_block,)
    return all(_compiled(kernel) for kernel in kernels)


def _compiled(kernel) -> bool:
    if kernel.signatures:
        return True
    cache_file = getattr(getattr(kernel, "_cache", None), "_cache_file", None)
    try:
        return cache_file is not None and bool(cache_file._load_index())
    except Exception:  # noqa: BLE001 - a cache numba cannot read is a miss
        return False


def _quiet() -> None:
    """Worker initialiser: the compile notice counts as said (the parent process says it once)."""
    from dpexp.numerics import compile_notice

    compile_notice.install().said = True


def _compile(cfg: dict) -> str:
    """Worker: one short run of ``cfg`` alone and, where its runs are batched, a lockstep batch of two
    (compiles its loop's run_block and run_points into numba's cache, or loads them)."""
    from dpexp.apps.api import simulate
    from dpexp.apps.runner import prepare
    from dpexp.config.validation import validate
    from dpexp.core.batch import integrate_batch

    prob = prepare(validate(cfg))[1]
    if prob.batch > 1:
        integrate_batch([prob, prob])
    return simulate(cfg).status


def warm(configs: Iterable[dict], workers: int | None = None) -> int:
    """Compile (or load) the loops of ``configs`` in parallel processes; returns how many loops.

    Parameters
    ----------
    configs : iterable of dict
        Plain resolved configs (OmegaConf.to_container) of the runs about to be made.
    workers : int or None
        Processes (None: one per core, at most one per loop). Nothing is started for fewer than two
        loops or one worker: the batch compiles a single loop as fast itself.
    """
    import concurrent.futures as cf
    import multiprocessing

    loops = distinct_loops(configs)
    n = min(len(loops), workers or os.cpu_count() or 1)
    if n < 2:
        return 0
    from dpexp.numerics import compile_notice

    compile_notice.install().on_start(None)  # the one line, said here (the workers keep quiet)
    with cf.ProcessPoolExecutor(n, mp_context=multiprocessing.get_context("spawn"),
                                initializer=_quiet) as pool:
        for future in [pool.submit(_compile, cfg) for cfg in loops]:
            try:
                future.result()
            except Exception:  # noqa: BLE001 - a warm-up that fails leaves the compiling to the batch
                continue
    return len(loops)
