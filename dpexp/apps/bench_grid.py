"""The grid rows of the benchmark (:mod:`dpexp.apps.bench`): the lockstep batch path beside the single-run
path, side by side in one sitting.

Each row is 16, 64, 256 or 1024 gain points (controller.K2_scale from 0.5 to 2) of 1000 s of the paper's
full Example-1 set-up (BASE) through the grid path of ``dpexp run grid=...``
(dpexp.apps.batch.run_many: validate, prepare, dpexp.core.batch.integrate_iter on every core, finish,
run.h5 and metrics.json written while the threads go on), or the same minus the files. ``lockstep`` is
sim.batch's default (batches of 16 points), ``single`` is sim.batch=off (each point alone, the grid path
before lockstep batches). Every row runs in a fresh process (kernels from the cache, one warm-up grid of
4 points), which reports its wall time and its peak resident memory (VmHWM). The last row is one batch
of all 1024 points (sim.batch=1024), for the peak memory of the largest batch.
"""

from __future__ import annotations

import json
import statistics
import subprocess
import sys
import tempfile
import time
from collections import deque
from pathlib import Path

import numpy as np

# The benchmark's set-up (dpexp.apps.bench): the paper's Example 1 at the MSS step and its logging.
BASE = ["ship=supply", "sea=state3", "sensors=paper", "controller=proposed", "sim.dt=0.05", "sim.log_dt=0.5"]
SIZES = ((16, 3), (64, 3), (256, 1), (1024, 1))  # points, repeats (median)
PATHS = {"lockstep": None, "single": "off"}  # sim.batch of each path (None: the config's default)
DURATION = 1000.0  # s per point


def run_grid(n: int, duration: float, root: Path | None, workers: int | None = None,
             batch: int | str | None = None) -> float:
    """n K2_scale points of one ship and sea through the grid path of ``dpexp run grid=...`` when
    ``root`` is given; without ``root`` the same minus the files (points prepared as the threads take
    them, each trajectory finished: signals and metrics). ``batch``: sim.batch (None: its default).
    Returns the wall time from the job's composed config on (Hydra composes it once per job, before
    the task starts: that cost is in the hydra figures)."""
    from omegaconf import OmegaConf

    from dpexp.apps.api import compose
    from dpexp.apps.batch import run_many
    from dpexp.apps.runner import finish, prepare
    from dpexp.config.validation import validate
    from dpexp.core.batch import integrate_iter

    extra = [] if batch is None else [f"sim.batch={batch}"]
    base = OmegaConf.to_container(compose([*BASE, f"sim.duration={duration}", *extra]), resolve=True)
    t = time.perf_counter()
    points = []
    for i, scale in enumerate(np.linspace(0.5, 2.0, n)):
        cfg = {**base, "controller": {**base["controller"], "K2_scale": float(scale)}}
        points.append((cfg, (root or Path()) / str(i), [f"controller.K2_scale={scale}"], None))
    if root is not None:
        for _ in run_many(points, workers):
            pass
        return time.perf_counter() - t
    queue: deque = deque()

    def problems():
        for cfg, _, _, _ in points:
            queue.append(prepare(validate(cfg)))
            yield queue[-1][1]

    for traj in integrate_iter(problems(), workers):
        eff, prob = queue.popleft()
        finish(eff, prob, traj)
    return time.perf_counter() - t


def row_main(argv: list[str]) -> None:
    """One row in this process: ``n repeats files batch`` -> prints a JSON line (wall times, peak)."""
    n, repeats, files, batch = int(argv[0]), int(argv[1]), argv[2] == "files", argv[3]
    batch_value = None if batch == "default" else batch
    with tempfile.TemporaryDirectory(prefix="dpexp-bench-") as tmp:
        run_grid(4, DURATION, Path(tmp) / "warm" if files else None, batch=batch_value)
        walls = [run_grid(n, DURATION, Path(tempfile.mkdtemp(dir=tmp)) if files else None, batch=batch_value)
                 for _ in range(repeats)]
    hwm = [ln for ln in Path("/proc/self/status").read_text().splitlines() if ln.startswith("VmHWM")]
    peak = float(hwm[0].split()[1]) / 1024.0 if hwm else float("nan")
    print(json.dumps({"walls_s": walls, "peak_MiB": peak}))


def _row(n: int, repeats: int, files: bool, batch: str | None) -> dict:
    code = "import sys; from dpexp.apps.bench_grid import row_main; row_main(sys.argv[1:])"
    out = subprocess.run([sys.executable, "-c", code, str(n), str(repeats), "files" if files else "none",
                          "default" if batch is None else str(batch)],
                         check=True, capture_output=True, text=True)
    got = json.loads(out.stdout.strip().splitlines()[-1])
    wall = statistics.median(got["walls_s"])
    return {"wall_s": wall, "runs_per_s": n / wall, "repeats": repeats, "peak_MiB": got["peak_MiB"]}


def bench_grid() -> dict:
    """Every row of SIZES x PATHS x (files, none), the paths one after the other for each size, and the
    speed-up of lockstep over single; then the one-batch row."""
    out: dict = {}
    for n, repeats in SIZES:
        for files in (True, False):
            kind = "files" if files else "no_files"
            rows = {path: _row(n, repeats, files, batch) for path, batch in PATHS.items()}
            rows["speedup"] = rows["lockstep"]["runs_per_s"] / rows["single"]["runs_per_s"]
            out[f"{n}_{kind}"] = rows
    out["1024_one_batch_no_files"] = {"lockstep": _row(1024, 1, False, 1024)}
    return out
