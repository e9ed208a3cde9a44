"""Sweeps: the per-sweep metrics table, resuming, and batched gain grids inside one job.

A sweep directory holds one run directory per point (Hydra's job number, or the point index of a
batched grid) and ``metrics.csv``: one row per run with its job number, directory, status, overrides and
metrics, sorted by job; ``metrics_units.csv`` beside it gives each column's unit. Each finished run
rewrites the table under a file lock, atomically; the end of a multirun and ``dpexp sweep collect DIR``
rebuild it from the run files, so its content depends only on the runs, not on the order they finished
or on interruptions.
"""

from __future__ import annotations

import copy
import itertools
import json
import math
import sys
from pathlib import Path
from typing import Any

import pandas as pd
import yaml
from hydra.experimental.callback import Callback
from omegaconf import DictConfig, OmegaConf

from dpexp.io.atomic import atomic_write, locked

TABLE = "metrics.csv"
UNITS_TABLE = "metrics_units.csv"  # beside metrics.csv: column,units (one row per column of the table)
TABLE_LOCK = f".{TABLE}.lock"
FIRST = ["job", "run_dir", "status"]
UNREADABLE = "unreadable"  # the status of a row whose run.h5 or metrics.json cannot be read
MAX_JSON = 16 << 20  # bytes: a metrics.json is a few kB


def override_columns(overrides: list[str]) -> dict[str, str]:
    """``key=value`` overrides as columns (group choices such as ``+sweep=NAME`` included)."""
    cols = {}
    for item in overrides:
        key, _, value = item.partition("=")
        cols[key.lstrip("+~")] = value
    return cols


def make_row(job: int, run_dir: str, status: str, overrides: list[str], metrics: dict) -> dict[str, Any]:
    """One table row: job, run_dir (relative to the sweep directory), status, overrides, metrics."""
    row: dict[str, Any] = {"job": job, "run_dir": run_dir, "status": status}
    row.update(override_columns(overrides))
    row.update({k: (math.nan if v is None else v) for k, v in metrics.items()})
    return row


def _write_table(sweep_dir: Path, rows: list[dict]) -> Path:
    """metrics.csv sorted by job (and grid point), the fixed columns first, the rest by name; replaced
    atomically. A caller that reads the table (or the runs) to write it holds the table's lock,
    ``locked(sweep_dir / TABLE_LOCK)`` (dpexp.io.atomic.locked, which the holder may take again), over
    the read and the write, as :func:`update_table` does."""
    frame = pd.DataFrame(rows, columns=None if rows else FIRST)
    first = [c for c in ("job", "point", "run_dir", "status") if c in frame.columns]
    if len(frame):
        frame = frame.sort_values(first[:2] if "point" in first else ["job"], kind="stable")
        frame = frame.reset_index(drop=True)
    frame = frame[first + sorted(c for c in frame.columns if c not in first)]
    units = units_frame(list(frame.columns))
    path = atomic_write(sweep_dir / TABLE, lambda tmp: frame.to_csv(tmp, index=False))
    atomic_write(sweep_dir / UNITS_TABLE, lambda tmp: units.to_csv(tmp, index=False))
    return path


def units_frame(columns: list[str]) -> pd.DataFrame:
    """metrics_units.csv: ``column`` (each column of metrics.csv, in its order) and ``units`` (a metric's
    SI unit, pint-parseable, from dpexp.core.metrics.UNITS; empty for job, point, run_dir, status, the
    overrides and a metric without one). Read it as
    ``pd.read_csv(path, index_col="column", keep_default_na=False)["units"]``."""
    from dpexp.core.metrics import UNITS

    return pd.DataFrame({"column": columns, "units": [UNITS.get(c, "") for c in columns]})


def update_table(sweep_dir: Path, *rows: dict[str, Any]) -> Path:
    """Put ``rows`` into ``sweep_dir/metrics.csv`` (replacing rows of the same jobs), under the table's
    lock, so concurrent writers never lose each other's rows; the table is replaced atomically, so a
    reader without the lock always sees a whole one. An unreadable table is started afresh (the end
    of the multirun rebuilds it from the run files)."""
    jobs = {int(r["job"]) for r in rows}
    with locked(sweep_dir / TABLE_LOCK):
        old = []
        if (sweep_dir / TABLE).is_file():
            try:
                table = pd.read_csv(sweep_dir / TABLE, dtype={"run_dir": str})
                old = [r for r in table.to_dict("records") if int(r["job"]) not in jobs]
            except (ValueError, KeyError, TypeError, pd.errors.ParserError, UnicodeDecodeError):
                old = []
        return _write_table(sweep_dir, [*old, *rows])


def _small_text(path: Path, limit: int = MAX_JSON) -> str:
    """The text of a small regular file; ValueError for anything else (a FIFO never blocks the reader)."""
    if not path.is_file():
        raise ValueError("not a regular file")
    if path.stat().st_size > limit:
        raise ValueError(f"{path.stat().st_size} bytes, too large for a run's record")
    return path.read_text(encoding="utf-8")


def _hydra_overrides(run_dir: Path) -> list[str]:
    """The overrides Hydra recorded for a run (``.hydra/overrides.yaml``), or [] if unreadable."""
    try:
        data = yaml.safe_load(_small_text(run_dir / ".hydra" / "overrides.yaml"))
    except (OSError, ValueError, RecursionError, yaml.YAMLError):
        return []
    return [str(o) for o in data] if isinstance(data, list) else []


def _read_metrics_json(path: Path) -> tuple[str, list, dict]:
    """(status, overrides, metrics) of a metrics.json; ValueError if it is not one."""
    data = json.loads(_small_text(path))
    if not (isinstance(data, dict) and isinstance(data.get("status"), str)
            and isinstance(data.get("metrics"), dict) and isinstance(data.get("overrides", []), list)):
        raise ValueError("not a dpexp metrics.json (needs status, metrics, overrides)")
    return data["status"], data.get("overrides", []), data["metrics"]


def _run_row(run_dir: Path, sweep_dir: Path, job: int) -> dict[str, Any] | None:
    """The row of one run directory, read from its run files (None if it holds no finished run).

    A run.h5 or metrics.json that cannot be read (damaged, truncated, not a regular file) gives a row
    with status ``unreadable`` (its overrides from Hydra's record, no metrics) and one line on stderr
    naming the file. Keys that would replace the row's own columns (job, point, run_dir, status) are
    left out.
    """
    from dpexp.io.store import RunFileError, error_line, read_summary

    rel = str(run_dir.relative_to(sweep_dir))
    h5, js = run_dir / "run.h5", run_dir / "metrics.json"
    try:
        if h5.exists() or h5.is_symlink():
            status, _, metrics, overrides = read_summary(h5)
        elif js.exists() or js.is_symlink():
            status, overrides, metrics = _read_metrics_json(js)
        else:
            return None
    except (RunFileError, OSError, ValueError, RecursionError) as err:
        line = str(err) if isinstance(err, RunFileError) else f"{js}: cannot be read ({error_line(err)})"
        print(f"dpexp: {line}; its row has status unreadable", file=sys.stderr)
        status, overrides, metrics = UNREADABLE, _hydra_overrides(run_dir), {}
    own = {"job", "point", "run_dir", "status"}
    overrides = [str(o) for o in overrides if str(o).partition("=")[0].lstrip("+~") not in own]
    return make_row(job, rel, status, overrides, {str(k): v for k, v in metrics.items() if k not in own})


def _numbered(directory: Path) -> list[Path]:
    dirs = (d for d in directory.iterdir() if d.is_dir() and d.name.isdigit())
    return sorted(dirs, key=lambda d: int(d.name))


def collect(sweep_dir: str | Path) -> Path:
    """Rebuild ``metrics.csv`` of a sweep (or grid) directory from its run files: one row per numbered
    run directory; a job directory that holds a batched grid gives one row per point (job, point)."""
    sweep_dir = Path(sweep_dir)
    if not sweep_dir.is_dir():
        what = "is not a directory" if sweep_dir.exists() else "no such directory"
        raise FileNotFoundError(f"DIR: {what}: {sweep_dir}")
    from dpexp.apps.manifest import job_count

    n_jobs = job_count(sweep_dir)  # the current sweep definition's jobs (its manifest), if known
    with locked(sweep_dir / TABLE_LOCK):  # no row a concurrent update_table adds is lost
        rows = []
        for job_dir in _numbered(sweep_dir):
            if n_jobs is not None and int(job_dir.name) >= n_jobs:
                continue  # a job of an earlier, larger definition of this sweep: kept on disk, not listed
            row = _run_row(job_dir, sweep_dir, int(job_dir.name))
            if row is not None:
                rows.append(row)
                continue
            for point_dir in _numbered(job_dir):  # a grid inside this job
                row = _run_row(point_dir, sweep_dir, int(job_dir.name))
                if row is not None:
                    rows.append({**row, "point": int(point_dir.name)})
        if not rows:
            raise FileNotFoundError(f"DIR: {sweep_dir} holds no numbered run directories (not a sweep)")
        return _write_table(sweep_dir, rows)


def grid_points(cfg: DictConfig) -> list[tuple[list[str], dict]]:
    """The points of ``cfg.grid``: (point overrides, plain job config without the grid) per point.

    ``mode: product`` takes every combination of the ``params`` lists (the last key varies fastest),
    ``zip`` takes them side by side (all lists of one length).
    """
    base = OmegaConf.to_container(cfg, resolve=True)
    grid = base.pop("grid")
    base["grid"] = None
    keys = list(grid["params"])
    values = [list(grid["params"][k]) for k in keys]
    if grid.get("mode", "product") == "zip":
        if len({len(v) for v in values}) > 1:
            raise ValueError("grid.params: with mode zip every list must have the same length")
        combos = list(zip(*values, strict=True))
    elif grid.get("mode", "product") == "product":
        combos = list(itertools.product(*values))
    else:
        raise ValueError(f"grid.mode: '{grid['mode']}' is not allowed; allowed: product, zip")
    points = []
    for combo in combos:
        point = copy.deepcopy(base)
        for key, value in zip(keys, combo, strict=True):
            *parents, leaf = key.split(".")
            node = point
            for part in parents:
                node = node.get(part) if isinstance(node, dict) else None
            if not isinstance(node, dict) or leaf not in node:
                raise KeyError(f"grid.params.{key}: unknown key")
            node[leaf] = value
        points.append(([f"{k}={_text(v)}" for k, v in zip(keys, combo, strict=True)], point))
    return points


def _text(value: Any) -> str:
    return json.dumps(value) if isinstance(value, (list, dict)) else str(value)


class SweepTableCallback(Callback):
    """Hydra callback: rebuild the sweep's metrics.csv from the run files when a multirun ends."""

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        sweep_dir = Path(config.hydra.sweep.dir)
        if sweep_dir.is_dir():
            path = collect(sweep_dir)
            rows = pd.read_csv(path)
            done = rows["status"].value_counts().to_dict() if len(rows) else {}
            print(f"dpexp: sweep table {path} ({len(rows)} runs: {done})")
