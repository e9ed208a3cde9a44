"""The Hydra application behind ``dpexp run``: one job = one run directory with run.h5 and metrics.json,
or, with ``grid=NAME``, one directory per grid point under the job's directory.

In a multirun every job also puts its row into the sweep directory's metrics.csv; a rerun into the same
sweep directory reuses every finished run made from the same config (resume).
"""

from __future__ import annotations

import math
import os
import sys
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from omegaconf import DictConfig

from dpexp.config.validation import ConfigError


def _summary(status: str, metrics: dict, where: Path, reused: bool) -> str:
    ts = metrics.get("settling_time", math.nan)
    settle = "never" if ts is None or math.isnan(ts) else f"{ts:.1f} s"
    return f"dpexp: {status}{' (reused)' if reused else ''}  settling_time={settle}  run={where / 'run.h5'}"


def run_point(cfg: DictConfig, run_dir: Path, overrides: list[str], progress: bool) -> tuple[str, dict, bool]:
    """Run (or reuse) one point into ``run_dir``; returns (status, metrics, reused). Never raises for a
    failed simulation or a failed write: the failure is recorded (dpexp.io.faults.record_failure) and
    its one line printed. The run directory is locked meanwhile (dpexp.io.atomic.locked): a process that
    finds it locked waits, then reuses the run the other one made from the same config."""
    from dpexp.apps.reuse import clean_temporaries, reusable
    from dpexp.apps.runner import run_job
    from dpexp.apps.sweepdir import SweepDirError, refuse_replacing
    from dpexp.io.atomic import LOCK, locked
    from dpexp.io.faults import mark_started, record_failure, shown
    from dpexp.io.store import config_text

    mark_started()
    resolved = config_text(cfg)
    try:
        with locked(run_dir / LOCK, f"dpexp: waiting for another process writing {shown(run_dir)}"):
            clean_temporaries(run_dir)
            old = reusable(run_dir, resolved)
            if old is not None:
                return old[0], old[1], True
            refuse_replacing(run_dir, resolved)  # another config's finished run stays as it is
            res = run_job(cfg, run_dir, overrides, progress, resolved)
            return res.status, res.metrics, False
    except SweepDirError:
        raise  # nothing is written into a directory that holds another experiment's run
    except ConfigError as err:
        if not _in_multirun():  # a run refused before it started: exit 2 (hydra_main)
            raise
        # a multirun's job refused at its start (its disk filled meanwhile, say): a row, the sweep goes on
        print(record_failure(run_dir, overrides, err), file=sys.stderr)
        return "failed", {}, False
    except Exception as err:  # noqa: BLE001 - a failed run is recorded, never raised, in a sweep
        print(record_failure(run_dir, overrides, err), file=sys.stderr)
        return "failed", {}, False


def _in_multirun() -> bool:
    return HydraConfig.initialized() and HydraConfig.get().mode == RunMode.MULTIRUN


GRID_BATCH = 32  # finished points per update of the grid's metrics.csv


def _grid(cfg: DictConfig, job_dir: Path, overrides: list[str]) -> list[dict]:
    """A batched grid inside one job: every point in its own directory, metrics.csv beside them.

    Points whose run.h5 exists from the same config are reused; the others stream through parallel
    threads (dpexp.apps.batch.run_many, which locks each point's directory), metrics.csv updated every
    GRID_BATCH finished points. A point that fails is a failed row; each distinct error is printed once.
    """
    from tqdm import tqdm

    from dpexp.apps.batch import run_many
    from dpexp.apps.reuse import reusable
    from dpexp.apps.sweep import grid_points, make_row
    from dpexp.config.validation import validate
    from dpexp.io.faults import mark_started

    points = grid_points(cfg)
    for _, point in points:
        validate(point)
    mark_started()
    rows: list[dict] = []

    def row(i: int, status: str, metrics: dict) -> dict:
        rows.append(make_row(i, str(i), status, [*overrides, *points[i][0]], metrics))
        return rows[-1]

    todo, texts, found = _grid_todo(points, job_dir)
    for i, old in found.items():
        row(i, *old)
    reused = len(found)
    table = _GridTable(job_dir, rows)
    with tqdm(total=len(todo), desc=f"dpexp grid {cfg.grid.name}", unit="run", delay=2.0,
              disable=None) as bar:  # no bar when stderr is not a terminal
        batch = ((points[i][1], job_dir / str(i), [*overrides, *points[i][0]], texts[i]) for i in todo)
        for done in run_many(batch, reuse=reusable):
            row(todo[done.index], done.status, done.metrics)
            reused += done.reused
            table.report(done.error)
            bar.update(1)
            table.update(GRID_BATCH)
    table.update(1)
    counts = {s: sum(r["status"] == s for r in rows) for s in dict.fromkeys(r["status"] for r in rows)}
    print(f"dpexp: grid {cfg.grid.name}: {len(points)} runs {counts} ({reused} reused); "
          f"table {job_dir / 'metrics.csv'}")
    return sorted(rows, key=lambda r: r["job"])


def _grid_todo(points: list, job_dir: Path) -> tuple[list[int], dict[int, str], dict[int, tuple]]:
    """(points to run, every point's config text, (status, metrics) of the points reused). A point
    directory holding another config's finished run stops the grid before any point runs."""
    from dpexp.apps.reuse import clean_temporaries, reusable
    from dpexp.apps.sweepdir import refuse_replacing
    from dpexp.io.store import config_text

    todo, texts, found = [], {}, {}
    for i, (_, point) in enumerate(points):
        clean_temporaries(job_dir / str(i))
        texts[i] = config_text(point)
        old = reusable(job_dir / str(i), texts[i])
        if old is None:
            refuse_replacing(job_dir / str(i), texts[i])
            todo.append(i)
        else:
            found[i] = old
    return todo, texts, found


class _GridTable:
    """The rows of a grid not yet in its metrics.csv, and the errors printed so far (each cause once:
    a full disk fails every point alike); a table that cannot be written is said once and the grid
    goes on (its rows are in memory)."""

    def __init__(self, job_dir: Path, rows: list[dict]):
        self.job_dir, self.rows, self.written, self.said = job_dir, rows, 0, set()

    def update(self, every: int) -> None:
        from dpexp.apps.sweep import update_table

        if len(self.rows) - self.written >= every:
            try:
                update_table(self.job_dir, *self.rows[self.written:])
            except OSError as err:
                from dpexp.io.faults import fault_line

                self.report(f"dpexp: error: {fault_line(err)}")
            self.written = len(self.rows)

    def report(self, line: str) -> None:
        """Print ``line`` unless one of the same cause was (the same fault at another point)."""
        import re

        cause = re.sub(r"(cannot write|details in) \S+", r"\1", line)
        if line and cause not in self.said:
            self.said.add(cause)
            print(line, file=sys.stderr)


def sweep_progress(sweep_dir: Path, now: float | None = None) -> str:
    """The multirun's progress line after a job (jobs may run in other processes, so the count is the
    sweep table's rows): a tqdm meter (done/total, elapsed since Hydra wrote multirun.yaml, time left)."""
    import time

    import pandas as pd
    from tqdm import tqdm

    table = sweep_dir / "metrics.csv"
    done = len(pd.read_csv(table)) if table.is_file() else 0
    total = os.environ.get("DPEXP_SWEEP_TOTAL", "")
    start = sweep_dir / "multirun.yaml"
    elapsed = (now or time.time()) - start.stat().st_mtime if start.is_file() else 0.0
    meter = tqdm.format_meter(done, int(total) if total.isdigit() else None, max(elapsed, 0.0), unit="run")
    return f"dpexp sweep: {meter}"


def job_value(cfg: DictConfig, status: str, metrics: dict) -> dict | float:
    """What a run's job returns to Hydra: with ``objective`` set, that metric (or sum, ``a+b``) as one
    float for a sweeper plugin to optimise (NaN for a run that failed, diverged or never settled); else
    the metrics."""
    if cfg.get("objective") is None:
        return metrics
    from dpexp.apps.tune_objective import metric_value, terms_of

    return metric_value(metrics, terms_of(cfg.objective, "objective")) if status == "ok" else math.nan


@hydra.main(version_base="1.3", config_path="../conf", config_name="config")  # dpexp/conf
def hydra_main(cfg: DictConfig) -> dict | float | None:
    """Run one job; a diverged run is a result, a failed run is reported and never stops a sweep.
    Exit codes (single run): 2 bad input or a directory holding another experiment's run, 1 a failed
    run (or a grid with a failed point), 0 otherwise; nothing escapes as a traceback. Returns the
    run's metrics, or with ``objective=METRIC`` one float (:func:`job_value`)."""
    from dpexp.io.faults import fault_line

    hc = HydraConfig.get()
    run_dir = Path(hc.runtime.output_dir).resolve()
    multirun = hc.mode == RunMode.MULTIRUN
    try:
        metrics, failed = _job(cfg, hc, run_dir, multirun)
    except (ConfigError, ValueError, KeyError) as err:
        from dpexp.config.suggest import with_hint

        print(f"dpexp: error: {with_hint(str(err).strip(chr(39)))}", file=sys.stderr)
        sys.exit(2)
    except Exception as err:  # noqa: BLE001 - one line, never Hydra's "Error executing job" traceback
        print(f"dpexp: error: {fault_line(err)}", file=sys.stderr)
        sys.exit(1)
    if failed and not multirun:
        sys.exit(1)
    return metrics


def _job(cfg: DictConfig, hc, run_dir: Path, multirun: bool) -> tuple[dict | float | None, bool]:
    """One job (a run or a grid) and its sweep-table rows; returns (what the job returns to Hydra:
    :func:`job_value`, None for a grid; whether anything failed)."""
    overrides = list(hc.overrides.task)
    if cfg.get("grid") is not None:
        rows = _grid(cfg, run_dir, overrides)
        if multirun:  # the grid's points as rows (job, point) of the sweep's table
            sweep_dir = Path(hc.sweep.dir).resolve()
            job = str(run_dir.relative_to(sweep_dir))
            _table(sweep_dir, *[{**r, "job": hc.job.num, "point": r["job"],
                                 "run_dir": f"{job}/{r['run_dir']}"} for r in rows])
        return None, any(r.get("status") == "failed" for r in rows)
    mode = cfg.sim.progress
    progress = mode == "on" or (mode == "auto" and not multirun and sys.stderr.isatty())
    status, metrics, reused = run_point(cfg, run_dir, overrides, progress)
    print(_summary(status, metrics, run_dir, reused))
    if multirun:
        from dpexp.apps.sweep import make_row

        sweep_dir = Path(hc.sweep.dir).resolve()
        if _table(sweep_dir, make_row(hc.job.num, str(run_dir.relative_to(sweep_dir)), status, overrides,
                                      metrics)):
            print(sweep_progress(sweep_dir), file=sys.stderr)
    return job_value(cfg, status, metrics), status == "failed"


def _table(sweep_dir: Path, *rows: dict) -> bool:
    """Put rows into the sweep's metrics.csv; a table that cannot be written is one line and the sweep
    goes on (the end of the multirun rebuilds it from the run files)."""
    from dpexp.apps.sweep import update_table
    from dpexp.io.faults import fault_line

    try:
        update_table(sweep_dir, *rows)
        return True
    except (OSError, ValueError) as err:
        print(f"dpexp: error: {fault_line(err)}", file=sys.stderr)
        return False
