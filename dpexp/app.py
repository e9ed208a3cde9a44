"""The Hydra application behind ``dpexp run``: one job = one run directory with run.h5 and metrics.json,
or, with ``grid=NAME``, one directory per grid point under the job's directory.

In a multirun every job also puts its row into the sweep directory's metrics.csv; a rerun into the same
sweep directory reuses every finished run made from the same config (resume).
"""

from __future__ import annotations

import math
import os
import sys
import traceback
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from omegaconf import DictConfig

from dpexp.validation import ConfigError


def _summary(status: str, metrics: dict, where: Path, reused: bool) -> str:
    ts = metrics.get("settling_time", math.nan)
    settle = "never" if ts is None or math.isnan(ts) else f"{ts:.1f} s"
    return f"dpexp: {status}{' (reused)' if reused else ''}  settling_time={settle}  run={where / 'run.h5'}"


def run_point(cfg: DictConfig, run_dir: Path, overrides: list[str], progress: bool) -> tuple[str, dict, bool]:
    """Run (or reuse) one point into ``run_dir``; returns (status, metrics, reused). Never raises for a
    failed simulation: the failure is written to metrics.json and error.txt."""
    from dpexp.runner import run_job
    from dpexp.store import config_text, write_metrics
    from dpexp.sweep import clean_temporaries, reusable

    clean_temporaries(run_dir)
    resolved = config_text(cfg)
    old = reusable(run_dir, resolved)
    if old is not None:
        return old[0], old[1], True
    try:
        res = run_job(cfg, run_dir, overrides, progress, resolved)
        return res.status, res.metrics, False
    except ConfigError:
        raise
    except Exception as err:  # noqa: BLE001 - a failed run is recorded, never raised, in a sweep
        run_dir.mkdir(parents=True, exist_ok=True)
        (run_dir / "error.txt").write_text(traceback.format_exc())
        write_metrics(run_dir / "metrics.json", {}, {}, "failed", overrides)
        print(f"dpexp: failed: {type(err).__name__}: {err} (details in {run_dir / 'error.txt'})",
              file=sys.stderr)
        return "failed", {}, False


GRID_BATCH = 32  # finished points per update of the grid's metrics.csv


def _grid(cfg: DictConfig, job_dir: Path, overrides: list[str]) -> dict:
    """A batched grid inside one job: every point in its own directory, metrics.csv beside them.

    Points whose run.h5 exists from the same config are reused; the others stream through parallel
    threads (dpexp.runner.run_many), metrics.csv updated every GRID_BATCH finished points.
    """
    from tqdm import tqdm

    from dpexp.runner import run_many
    from dpexp.store import config_text
    from dpexp.sweep import clean_temporaries, grid_points, make_row, reusable, update_table
    from dpexp.validation import validate

    points = grid_points(cfg)
    for _, point in points:
        validate(point)
    counts: dict[str, int] = {}

    def row(i: int, status: str, metrics: dict) -> dict:
        counts[status] = counts.get(status, 0) + 1
        return make_row(i, str(i), status, [*overrides, *points[i][0]], metrics)

    todo, done, texts = [], [], {}
    for i, (_, point) in enumerate(points):
        clean_temporaries(job_dir / str(i))
        texts[i] = config_text(point)
        old = reusable(job_dir / str(i), texts[i])
        if old is None:
            todo.append(i)
        else:
            done.append(row(i, *old))
    if done:
        update_table(job_dir, *done)
    with tqdm(total=len(todo), desc=f"dpexp grid {cfg.grid.name}", unit="run", delay=2.0) as bar:
        batch = ((points[i][1], job_dir / str(i), [*overrides, *points[i][0]], texts[i]) for i in todo)
        rows = []
        for j, result in run_many(batch):
            rows.append(row(todo[j], result.status, result.metrics))
            bar.update(1)
            if len(rows) == GRID_BATCH or j == len(todo) - 1:
                update_table(job_dir, *rows)
                rows = []
    print(f"dpexp: grid {cfg.grid.name}: {len(points)} runs {counts} ({len(points) - len(todo)} reused); "
          f"table {job_dir / 'metrics.csv'}")
    import pandas as pd

    return pd.read_csv(job_dir / "metrics.csv", dtype={"run_dir": str}).to_dict("records")


def _sweep_progress(sweep_dir: Path) -> str:
    import pandas as pd

    table = sweep_dir / "metrics.csv"
    done = len(pd.read_csv(table)) if table.is_file() else 0
    total = os.environ.get("DPEXP_SWEEP_TOTAL", "?")
    return f"dpexp sweep: {done}/{total} runs done"


@hydra.main(version_base="1.3", config_path="conf", config_name="config")
def hydra_main(cfg: DictConfig) -> dict | None:
    """Run one job; a diverged run is a result, a failed run is reported and never stops a sweep."""
    from dpexp.sweep import make_row, update_table

    hc = HydraConfig.get()
    run_dir = Path(hc.runtime.output_dir).resolve()
    multirun = hc.mode == RunMode.MULTIRUN
    overrides = list(hc.overrides.task)
    mode = cfg.sim.progress
    progress = mode == "on" or (mode == "auto" and not multirun and sys.stderr.isatty())
    try:
        if cfg.get("grid") is not None:
            rows = _grid(cfg, run_dir, overrides)
            if multirun:  # the grid's points as rows (job, point) of the sweep's table
                sweep_dir = Path(hc.sweep.dir).resolve()
                job = str(run_dir.relative_to(sweep_dir))
                update_table(sweep_dir, *[{**r, "job": hc.job.num, "point": r["job"],
                                           "run_dir": f"{job}/{r['run_dir']}"} for r in rows])
            return None
        status, metrics, reused = run_point(cfg, run_dir, overrides, progress)
    except (ConfigError, ValueError, KeyError) as err:
        print(f"dpexp: error: {str(err).strip(chr(39))}", file=sys.stderr)
        sys.exit(2)
    print(_summary(status, metrics, run_dir, reused))
    if multirun:
        sweep_dir = Path(hc.sweep.dir).resolve()
        update_table(sweep_dir, make_row(hc.job.num, str(run_dir.relative_to(sweep_dir)), status,
                                         overrides, metrics))
        print(_sweep_progress(sweep_dir), file=sys.stderr)
    elif status == "failed":
        sys.exit(1)
    return metrics
