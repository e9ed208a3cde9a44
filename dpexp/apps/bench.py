"""The performance benchmark (``make bench``, ``python -m dpexp.apps.bench``): a table and
runs/bench/bench.json.

Every figure is the median of repeated runs after a warm-up, on the paper's full set-up: ship=supply,
sea=state3 (waves with the "corrected" cut-off, bias, wind, current), sensors=paper (noise, low-pass,
notch), the proposed law, dt = 0.05 s, log_dt = 0.5 s.

* single: one run of 250, 1000 and 4000 s with engine.integrate (simulated seconds per wall second).
* loops: one 1000 s run of the paper's loop, of the proposed law fed the passive observer's estimates and of
  the PID on the observer (the industrial loop), and each one's ratio to the paper's loop.
* reference: the numpy per-step loop (dpexp.core.reference) on 100 s, scaled linearly to 1000 s, and the
  ratio to the compiled 1000 s run.
* grid: 16, 64, 256 and 1024 gain points of 1000 s through the grid path of ``dpexp run grid=...``,
  in lockstep batches (sim.batch's default) and one point at a time (sim.batch=off), with and without
  files, each in a fresh process (its peak memory): :mod:`dpexp.apps.bench_grid`.
* hydra: ``dpexp run -m`` of 8 short jobs against 1 job (subprocesses): the marginal cost per job, beside
  the same multirun of a no-op Hydra app on dpexp's config (Hydra's own per-job cost).
* compile: the first run in a fresh process with an empty NUMBA_CACHE_DIR, then with that cache.
* memory: peak resident memory (ru_maxrss) of a process running one 1000 s and one 20,000 s run.
"""

from __future__ import annotations

import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from dpexp.apps.bench_grid import BASE, bench_grid
from dpexp.apps.bench_table import cpu_model, table
from dpexp.io.atomic import atomic_write

OUT = Path("runs") / "bench" / "bench.json"


def _config(duration: float, extra: tuple[str, ...] = ()):
    from dpexp.apps.api import compose
    from dpexp.config.validation import validate

    return validate(compose([*BASE, f"sim.duration={duration}", *extra]))


def _median(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def bench_single() -> dict:
    """Median wall time of one run, and simulated seconds per wall second, for 250, 1000, 4000 s."""
    from dpexp.apps.runner import prepare
    from dpexp.core import engine as eng

    out = {}
    for duration, repeats in ((250, 15), (1000, 9), (4000, 5)):
        prob = prepare(_config(duration))[1]
        eng.integrate(prob)  # warm-up

        def one(p=prob):
            eng.run_noise.cache_clear()  # a single run draws its noise: timed
            eng.integrate(p)

        wall = _median(one, repeats)
        out[str(duration)] = {"wall_s": wall, "sim_s_per_wall_s": duration / wall, "repeats": repeats}
    return out


# The industrial loop beside the paper's: law, what it is fed, observer (controller.* and observer=).
LOOPS = {
    "proposed, paper's signals": (),
    "proposed on the observer": ("observer=passive", "controller.velocity=observer",
                                 "controller.position=observer"),
    "PID on the observer": ("controller=pid", "observer=passive"),
}


def bench_loops() -> dict:
    """Median wall time of one 1000 s run of each loop of LOOPS, and its ratio to the paper's loop."""
    from dpexp.apps.runner import prepare
    from dpexp.core import engine as eng

    out = {}
    for name, extra in LOOPS.items():
        prob = prepare(_config(1000, extra))[1]
        eng.integrate(prob)  # warm-up (and compile)
        out[name] = {"wall_s": _median(lambda p=prob: (eng.run_noise.cache_clear(), eng.integrate(p)), 9)}
    base = out[next(iter(LOOPS))]["wall_s"]
    for v in out.values():
        v["ratio"] = v["wall_s"] / base
    return out


def bench_reference(compiled_1000: float) -> dict:
    """The numpy per-step loop on 100 s (median of 2), scaled by 10 to 1000 s; ratio to the engine."""
    from dpexp.apps.runner import prepare
    from dpexp.core.reference import integrate_reference

    cfg = _config(100)
    field = prepare(cfg)[1].waves
    wall = _median(lambda: integrate_reference(cfg, field), 2)
    return {"duration_s": 100, "wall_s": wall, "scaled_1000_s": 10 * wall,
            "sim_s_per_wall_s": 100 / wall, "ratio": 10 * wall / compiled_1000}


def _wall(cmd: list[str]) -> float:
    t = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True)
    return time.perf_counter() - t


_NOOP_APP = """import hydra


@hydra.main(version_base="1.3", config_path={conf!r}, config_name="config")
def main(cfg):
    return None


main()
"""


def bench_hydra(n: int = 8) -> dict:
    """Per-job cost of ``dpexp run -m`` (N jobs against 1 job, subprocesses), beside the same multirun of
    a Hydra app that composes dpexp's config and does nothing (Hydra's own per-job cost: composing each
    job twice, its .hydra files and logging) and one run in-process (a fresh seed each: wave draw
    included)."""
    from dpexp.apps.api import compose, simulate

    short = ["sea=state3", "sim.duration=20", "sim.log_dt=1"]
    seeds = ",".join(str(s) for s in range(n))
    with tempfile.TemporaryDirectory(prefix="dpexp-bench-") as tmp:
        noop = Path(tmp) / "noop_app.py"
        noop.write_text(_NOOP_APP.format(conf=str(Path(__file__).parent.parent / "conf")))
        apps = {"dpexp": [sys.executable, "-m", "dpexp.cli", "run", "-m"],
                "noop": [sys.executable, str(noop), "-m", "~hydra.callbacks.sweep_table"]}
        out = {}
        for name, cmd in apps.items():
            for jobs, sweep in ((1, "0"), (n, seeds)):
                out[f"{name}_{jobs}"] = _median(lambda c=cmd, sw=sweep: _wall(
                    [*c, *short, f"sim.seed={sw}", f"hydra.sweep.dir={tempfile.mkdtemp(dir=tmp)}"]), 3)
    fresh = iter(range(1000, 2000))
    simulate(compose(short))
    inproc = _median(lambda: simulate(compose([*short, f"sim.seed={next(fresh)}"])), 5)
    per_job = (out[f"dpexp_{n}"] - out["dpexp_1"]) / (n - 1)
    own = (out[f"noop_{n}"] - out["noop_1"]) / (n - 1)
    return {"jobs": n, **{f"multirun_{k}_s": v for k, v in out.items()}, "per_job_s": per_job,
            "hydra_own_per_job_s": own, "dpexp_adds_per_job_s": per_job - own,
            "in_process_run_s": inproc}


_TIMED = """
import resource, time, sys
t0 = time.perf_counter()
from dpexp.apps.bench import _config
from dpexp.apps.runner import prepare
from dpexp.core import engine as eng
prob = prepare(_config(float(sys.argv[1])))[1]
t1 = time.perf_counter()
eng.integrate(prob)
t2 = time.perf_counter()
hwm = [ln for ln in open("/proc/self/status") if ln.startswith("VmHWM")]
rss = float(hwm[0].split()[1]) if hwm else resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(t1 - t0, t2 - t1, rss / 1024.0)
"""


def _timed(duration: float, env: dict) -> tuple[float, float, float]:
    out = subprocess.run([sys.executable, "-c", _TIMED, str(duration)], check=True, capture_output=True,
                         text=True, env=env)
    setup, run, rss = (float(v) for v in out.stdout.split())
    return setup, run, rss


def bench_compile() -> dict:
    """First integrate in a fresh process with an empty cache (compile included), then cached."""
    with tempfile.TemporaryDirectory(prefix="dpexp-numba-") as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        _, cold, _ = _timed(10, env)
        _, warm, _ = _timed(10, env)
        _, warm2, _ = _timed(10, env)
    return {"first_run_empty_cache_s": cold, "first_run_cached_s": min(warm, warm2), "duration_s": 10}


def bench_memory() -> dict:
    """Peak resident memory (VmHWM: ru_maxrss survives exec) of a process with one run of 1000 s and of
    20,000 s (default cache)."""
    small, big = _timed(1000, dict(os.environ)), _timed(20000, dict(os.environ))
    return {"maxrss_1000_s_MiB": small[2], "maxrss_20000_s_MiB": big[2], "wall_20000_s": big[1],
            "log_rows_20000_s": int(20000 / 0.5) + 1}


def main() -> int:
    machine = f"{os.cpu_count()} CPUs, {cpu_model()}"
    t = time.perf_counter()
    single = bench_single()
    r = {"machine": machine, "single": single, "loops": bench_loops(),
         "reference": bench_reference(single["1000"]["wall_s"]),
         "grid": bench_grid(), "hydra": bench_hydra(), "compile": bench_compile(), "memory": bench_memory()}
    r["bench_wall_s"] = time.perf_counter() - t
    r["self_maxrss_MiB"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    print(table(r))
    atomic_write(OUT, lambda tmp: tmp.write_text(json.dumps(r, indent=2)))
    print(f"wrote {OUT} in {r['bench_wall_s']:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
