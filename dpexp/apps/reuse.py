"""Reusing finished runs: a run directory's run.h5 is reused when it was made from the same resolved
config and the same content of every input file (MSS vessel files, a user's component modules), and
what a killed writer left in a run directory is removed first. ``dpexp run`` and the grids of
:mod:`dpexp.apps.sweep` resume through these."""

from __future__ import annotations

import functools
import sys
from pathlib import Path

import yaml

from dpexp.io.atomic import TMP_SUFFIX, owner_gone


def clean_temporaries(run_dir: Path) -> int:
    """Remove the temporary files in ``run_dir`` whose writer is gone (dpexp.io.atomic.owner_gone): what a
    killed process left, never a file another live process is writing; returns how many."""
    try:
        stale = [p for p in run_dir.glob(f".*{TMP_SUFFIX}") if owner_gone(p)] if run_dir.is_dir() else []
    except OSError:
        return 0
    removed = 0
    for path in stale:
        try:
            path.unlink()
            removed += 1
        except OSError:  # gone meanwhile, or a directory we may not change: nothing to do
            pass
    return removed


def reusable(run_dir: Path, resolved: str) -> tuple[str, dict] | None:
    """(status, metrics) of the finished run in ``run_dir`` if it was made from the same resolved config
    and the same content of every input file (:func:`inputs_unchanged`), else None. A run.h5 is complete
    whenever it exists (it is written atomically); a failed run is not reused; an unreadable one is run
    again, with one line on stderr."""
    from dpexp.io.store import RunFileError, read_header, same_experiment

    path = run_dir / "run.h5"
    if not path.is_file():
        return None
    try:
        head = read_header(path)
    except RunFileError as err:
        print(f"dpexp: {err}; running it again", file=sys.stderr)
        return None
    if not same_experiment(head.config, resolved) or head.status not in ("ok", "diverged"):
        return None
    return (head.status, head.metrics) if inputs_unchanged(head.inputs, resolved) else None


_TOLD: set[str] = set()  # changed input files already reported in this process


def inputs_unchanged(stored: dict[str, str], resolved: str) -> bool:
    """True if the input files of the resolved config (dpexp.physics.mss_file.input_files) are exactly those a
    run recorded (its ``inputs`` attribute, path -> sha256) with the same content now. Hashes are cached
    per file version (dpexp.physics.mss_file.file_sha256): a grid's points hash a file once."""
    from dpexp.physics.mss_file import file_sha256, input_files

    hydro_file, fluid_memory, components = _ship_inputs(resolved)
    expected = [str(f) for f in input_files(hydro_file, fluid_memory)] if hydro_file else []
    expected += [str(Path(c).expanduser().resolve()) for c in components]
    for path in expected:
        try:
            same = path in stored and file_sha256(path) == stored[path]
        except OSError:
            same = False
        if not same:
            if path not in _TOLD:
                _TOLD.add(path)
                why = "its content changed since" if path in stored else "it is not recorded in"
                print(f"dpexp: input file {path}: {why} the earlier run; running again (and every "
                      "run that read it)", file=sys.stderr)
            return False
    return set(stored) == set(expected)


@functools.lru_cache(maxsize=256)
def _ship_inputs(resolved: str) -> tuple[str | None, bool, tuple[str, ...]]:
    """(ship.hydro_file, ship.fluid_memory, the components loaded from .py files) of a resolved config
    text: controller.component, loads.*.component, actuators.component, observer.component and
    sensors.component that name a file."""
    try:
        cfg = yaml.load(resolved, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader)) or {}
    except yaml.YAMLError:
        return None, False, ()
    if not isinstance(cfg, dict):
        return None, False, ()
    entries = [cfg.get(group) for group in ("controller", "actuators", "observer", "sensors")]
    if isinstance(cfg.get("loads"), dict):
        entries += list(cfg["loads"].values())
    files = tuple(e["component"] for e in entries if isinstance(e, dict)
                  and isinstance(e.get("component"), str) and e["component"].endswith(".py"))
    ship = cfg.get("ship")
    if not isinstance(ship, dict):
        return None, False, files
    return ship.get("hydro_file") or None, bool(ship.get("fluid_memory")), files
