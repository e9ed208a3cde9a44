"""The identity of a multirun's sweep directory: it never mixes two experiments.

Before Hydra starts a multirun, :func:`prepare` (called by ``dpexp run -m``) fixes the sweep directory and
writes its manifest ``sweep.json`` (the overrides of every job, in job order):

- a sweep directory named by a config (a sweep file's ``runs/sweeps/NAME``) gets the sweep's fixed
  overrides in its name (``runs/sweeps/NAME@controller=baseline``), so the same sweep file run once per
  control law, ship or sea state keeps every result;
- a time-stamped directory is resolved once (Hydra would resolve it per job);
- a directory given with ``hydra.sweep.dir`` is used as given;
- a rerun into a directory whose job N holds a finished run of other overrides is refused (one line, exit
  2, nothing run): a result is never replaced by another experiment's;
- metrics.csv is pruned to the jobs of the current definition (a sweep shrunk on rerun leaves no stale
  rows; the run directories of the dropped jobs stay on disk untouched).
"""

from __future__ import annotations

import hashlib
import json
import re
from datetime import datetime, timezone
from pathlib import Path

from dpexp.apps.manifest import MANIFEST, _old_jobs
from dpexp.config.schema import EXECUTION_KEYS
from dpexp.io.atomic import atomic_write

_IGNORED = ("hydra", "sweep", "paths.runs", *EXECUTION_KEYS)  # keys that do not change what is computed


class SweepDirError(ValueError):
    """A sweep directory that cannot take this sweep; ``str(err)`` is one line."""


def _key(override: str) -> str:
    return override.split("=", 1)[0].lstrip("+~")


def fixed_tag(fixed: list[str]) -> str:
    """``@key=value,...`` of the fixed overrides that change what is computed ('' if none): readable,
    file-system safe, and at most about 100 characters (a hash of the whole beyond)."""
    kept = sorted(o for o in fixed if not _key(o).startswith(_IGNORED))
    if not kept:
        return ""
    text = ",".join(kept)
    safe = re.sub(r"[^A-Za-z0-9_.,=+\-\[\]]", "_", text)
    if len(safe) > 100:
        safe = f"{safe[:80]}~{hashlib.sha1(text.encode()).hexdigest()[:12]}"
    return "@" + safe


def _quote(path: str) -> str:
    """A path as a Hydra override value (quoted, so commas, spaces and '=' survive)."""
    return "'" + path.replace("\\", "\\\\").replace("'", "\\'") + "'"


def sweep_dir(overrides: list[str], fixed: list[str]) -> tuple[Path, bool]:
    """The sweep directory of a multirun and whether the user named it (``hydra.sweep.dir=``)."""
    from omegaconf import OmegaConf

    from dpexp.apps.api import compose

    cfg = compose(fixed, return_hydra_config=True)
    given = any(_key(o) == "hydra.sweep.dir" for o in overrides)
    raw = OmegaConf.to_container(cfg.hydra.sweep, resolve=False)["dir"]
    path = Path(str(cfg.hydra.sweep.dir))
    if not given and "${now:" not in str(raw):
        path = path.with_name(path.name + fixed_tag(fixed))
    return path, given


def _columns(overrides: list[str]) -> dict[str, str]:
    """A job's overrides as key -> value, without Hydra's own keys (a run's task overrides never hold
    them; ``hydra.sweep.dir`` or a launcher does not change what a job computes) and the EXECUTION_KEYS."""
    from dpexp.apps.sweep import override_columns

    return {k: v for k, v in override_columns(overrides).items()
            if not k.startswith("hydra") and k not in EXECUTION_KEYS}


def _finished_overrides(run_dir: Path) -> dict | None:
    """The overrides (as key -> value) of the finished run in ``run_dir`` (None if there is none)."""
    meta = run_dir / "metrics.json"
    try:
        data = json.loads(meta.read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(data, dict) or data.get("status") not in ("ok", "diverged"):
        return None
    return _columns([str(o) for o in data.get("overrides", [])])


def _holds_result(run_dir: Path) -> bool:
    """Whether ``run_dir`` holds a finished run, or is a grid job holding one."""
    if _finished_overrides(run_dir) is not None:
        return True
    points = run_dir.glob("[0-9]*/metrics.json") if run_dir.is_dir() else ()
    return any(_finished_overrides(p.parent) is not None for p in points)


def check_conflicts(directory: Path, jobs: list[list[str]], given: bool) -> None:
    """Refuse a sweep whose job N would replace a finished run of other overrides in ``directory``."""
    old = _old_jobs(directory)
    for i, job in enumerate(jobs):
        want = _columns(job)
        if old is not None and i < len(old):
            have = _columns(old[i])
            if have == want:
                continue
            finished = _holds_result(directory / str(i))
        else:
            have = _finished_overrides(directory / str(i))
            finished = have is not None and have != want
        if finished:
            diff = "; ".join(f"{k}: {have.get(k, 'unset')} there, {want.get(k, 'unset')} now"
                             for k in sorted(set(have) | set(want)) if have.get(k) != want.get(k))
            key = "hydra.sweep.dir" if given else "the sweep's fixed overrides"
            raise SweepDirError(
                f"{key}: {directory} holds job {i} of another sweep ({diff}); nothing was run. Rerun that "
                f"sweep to resume it, or choose a new directory with hydra.sweep.dir=DIR")


def prune_table(directory: Path, n_jobs: int) -> None:
    """Drop the rows of jobs >= ``n_jobs`` from ``directory/metrics.csv`` (under the table's lock)."""
    import pandas as pd

    from dpexp.apps.sweep import TABLE, TABLE_LOCK, _write_table
    from dpexp.io.atomic import locked

    table = directory / TABLE
    if not table.is_file():
        return
    with locked(directory / TABLE_LOCK):
        try:
            rows = pd.read_csv(table, dtype={"run_dir": str})
        except (OSError, ValueError):
            return  # unreadable: the end of the sweep rebuilds it from the run files
        if "job" in rows and (rows["job"] >= n_jobs).any():
            _write_table(directory, rows[rows["job"] < n_jobs].to_dict("records"))


def prepare(overrides: list[str], fixed: list[str], jobs: list[list[str]]) -> list[str]:
    """Fix the sweep directory of a multirun, check it, write its manifest; returns the overrides for
    Hydra (with ``hydra.sweep.dir`` set to the literal directory)."""
    directory, given = sweep_dir(overrides, fixed)
    if directory.exists() and not directory.is_dir():
        raise SweepDirError(f"hydra.sweep.dir: {directory} is a file, not a directory")
    if directory.is_dir():
        check_conflicts(directory, jobs, given)
    manifest = {"jobs": jobs, "fixed": fixed,
                "updated": datetime.now(timezone.utc).isoformat(timespec="seconds")}
    text = json.dumps(manifest, indent=1)
    atomic_write(directory / MANIFEST, lambda tmp: tmp.write_text(text + "\n"))
    prune_table(directory, len(jobs))
    rest = [o for o in overrides if _key(o) != "hydra.sweep.dir"]
    return [*rest, f"hydra.sweep.dir={_quote(str(directory))}"]


def _flat(data: object, prefix: str = "") -> dict[str, object]:
    if not isinstance(data, dict):
        return {prefix: data}
    out: dict[str, object] = {}
    for key, value in data.items():
        out.update(_flat(value, f"{prefix}.{key}" if prefix else str(key)))
    return out


def config_difference(old: str, new: str, most: int = 3) -> str:
    """The first ``most`` keys in which two resolved config texts differ, as 'key: old there, new now'."""
    import yaml

    a, b = (_flat(yaml.safe_load(t) or {}) for t in (old, new))
    keys = [k for k in sorted(set(a) | set(b)) if a.get(k, "unset") != b.get(k, "unset")]
    shown = "; ".join(f"{k}: {a.get(k, 'unset')} there, {b.get(k, 'unset')} now" for k in keys[:most])
    return shown + (f"; and {len(keys) - most} more" if len(keys) > most else "")


def refuse_replacing(run_dir: Path, resolved: str) -> None:
    """Raise SweepDirError if ``run_dir`` holds a finished (ok or diverged) run of another config: a
    result is never replaced by another experiment's (an unreadable or failed run may be redone)."""
    from dpexp.io.store import RunFileError, read_header, same_experiment

    path = run_dir / "run.h5"
    if not path.is_file():
        return
    try:
        head = read_header(path)
    except RunFileError:
        return
    if head.status in ("ok", "diverged") and not same_experiment(head.config, resolved):
        raise SweepDirError(f"{run_dir}: holds a finished run of another config "
                            f"({config_difference(head.config, resolved)}); not replaced: choose another "
                            "hydra.sweep.dir or hydra.run.dir, or move that run away")
