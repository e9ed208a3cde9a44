"""HDF5 run files (``run.h5``, schema version 1) and ``metrics.json``: atomic writes and a reader.

Every file is written atomically (dpexp.io.atomic), so a killed process never leaves a partial run file.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path

import h5py
import numpy as np
import yaml
from omegaconf import DictConfig, OmegaConf

from dpexp._version import __version__
from dpexp.io.atomic import atomic_write, disk_errno
from dpexp.io.h5writer import Writer

SCHEMA_VERSION = 1


@dataclass
class RunResult:
    """One run in memory: named signals (HDF5 paths), units, status, metrics and provenance."""

    signals: dict[str, np.ndarray]
    units: dict[str, str]
    status: str
    metrics: dict[str, float]
    config: str = ""
    overrides: list[str] = field(default_factory=list)
    seed: int = 0
    attrs: dict[str, str] = field(default_factory=dict)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.signals[name]


def root_attributes(result: RunResult) -> dict:
    """The root attributes of a run file (schema version 1: the README's Outputs section)."""
    return {"schema_version": SCHEMA_VERSION, "dpexp_version": __version__, "config": result.config,
            "overrides": json.dumps(result.overrides), "seed": result.seed, "status": result.status,
            "created": datetime.now(timezone.utc).isoformat(timespec="seconds"), **result.attrs}


def write_run(path: str | Path, result: RunResult, compression: str = "none") -> Path:
    """Write ``result`` to ``path`` (run.h5) atomically; metrics go to the /metrics group's attributes.

    ``compression`` "gzip" compresses the large datasets (level 4, shuffled); "none" writes them raw.
    The file is written through h5py's low-level API (:class:`dpexp.io.h5writer.Writer`), several times
    faster than its high-level objects for the ~20 datasets and ~60 attributes of a run.
    A failure while writing (a full disk, say) leaves no file and no temporary, every HDF5 object
    closed, and raises OSError(errno, strerror, path) whenever the cause has an errno.
    """
    root = root_attributes(result)
    # the data, its strings and room for the metadata: reserved before HDF5 writes (dpexp.io.h5writer.reserve)
    reserve = sum(v.nbytes for v in result.signals.values()) + len(result.config) * 2 + (64 << 10)

    def write(tmp: Path) -> None:
        with Writer(tmp, reserve) as f:
            for key, value in root.items():
                f.attr(f.fid, key, value)
            for name, data in result.signals.items():
                big = compression == "gzip" and data.ndim >= 2 and data.size > 4096
                f.dataset(name, data, {"units": result.units.get(name, "")}, gzip=big)
            f.group("metrics", result.metrics)

    try:
        return atomic_write(Path(path), write)
    except (OSError, RuntimeError) as err:
        code = disk_errno(err)
        if code is None:
            raise
        failed = OSError(code, os.strerror(code), str(path))
        failed.writing = True
        raise failed from err


def write_metrics(path: str | Path, metrics: dict[str, float], units: dict[str, str], status: str,
                  overrides: list[str] | None = None) -> Path:
    """metrics.json, atomically; NaN becomes null (strict JSON)."""
    clean = {k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in metrics.items()}
    data = {"status": status, "metrics": clean, "units": units, "overrides": list(overrides or [])}
    text = json.dumps(data, indent=2, sort_keys=True)
    return atomic_write(Path(path), lambda tmp: tmp.write_text(text + "\n"))


def config_text(cfg: DictConfig | dict) -> str:
    """The resolved config as YAML text (without the hydra node): what run.h5 stores as its ``config``
    attribute and what resuming compares."""
    data = OmegaConf.to_container(cfg, resolve=True) if isinstance(cfg, DictConfig) else cfg
    data = {k: v for k, v in data.items() if k != "hydra"}
    return yaml.dump(data, Dumper=getattr(yaml, "CSafeDumper", yaml.SafeDumper), sort_keys=False)


class RunFileError(ValueError):
    """A run file that cannot be read: missing, truncated, not HDF5, or not a dpexp run file.

    ``str(err)`` is one line naming the path and the cause.
    """


_REQUIRED = ("schema_version", "dpexp_version", "config", "overrides", "seed", "status", "created")


def error_line(err: BaseException) -> str:
    """The first line of an error message, at most 160 characters, with its type."""
    text = (str(err).strip().splitlines() or [""])[0].strip("'")
    text = text if len(text) <= 160 else text[:157] + "..."
    return f"{type(err).__name__}: {text}" if text else type(err).__name__


def _check_version(f: h5py.File, path: str | Path) -> None:
    """Refuse a file that is not a dpexp run file of this schema version (RunFileError)."""
    found = f.attrs.get("schema_version")
    if found is None:
        raise RunFileError(f"{path}: not a dpexp run file, or damaged (no schema_version attribute)")
    if np.ndim(found) != 0 or not np.issubdtype(np.asarray(found).dtype, np.integer) \
            or int(found) != SCHEMA_VERSION:
        raise RunFileError(f"{path}: schema_version {found} is not {SCHEMA_VERSION}")
    missing = [k for k in _REQUIRED if k not in f.attrs]
    if missing or "metrics" not in f:
        raise RunFileError(f"{path}: not a dpexp run file (missing {', '.join(missing) or '/metrics'})")


@contextmanager
def _reading(path: str | Path) -> Iterator[h5py.File]:
    """The run file open for reading; every error on the way in or while reading becomes one
    RunFileError naming ``path`` (a missing, truncated, non-HDF5 or wrong-schema file)."""
    try:
        if not Path(path).is_file():  # a directory, a FIFO (h5py would block on it), a device
            raise RunFileError(f"{path}: {'not a regular file' if Path(path).exists() else 'no such file'}")
        with h5py.File(path, "r") as f:
            _check_version(f, path)
            yield f
    except RunFileError:
        raise
    except FileNotFoundError:
        raise RunFileError(f"{path}: no such file") from None
    except (OSError, KeyError, ValueError, TypeError, AttributeError, RuntimeError) as err:
        raise RunFileError(f"{path}: cannot be read ({error_line(err)})") from None


@dataclass
class RunHeader:
    """What resuming and tables need of a run file: its root attributes and metrics, no signals.

    ``inputs`` maps each input file the run read (absolute path) to its sha256 (empty for none, or for
    a file written before inputs were recorded).
    """

    status: str
    config: str
    metrics: dict[str, float]
    overrides: list[str]
    inputs: dict[str, str]


def read_header(path: str | Path) -> RunHeader:
    """The :class:`RunHeader` of a run.h5; RunFileError (one line) if it cannot be read."""
    with _reading(path) as f:
        metrics = {k: float(v) for k, v in f["metrics"].attrs.items()}
        overrides = json.loads(f.attrs["overrides"])
        inputs = json.loads(f.attrs["inputs"]) if "inputs" in f.attrs else {}
        if not isinstance(overrides, list) or not isinstance(inputs, dict):
            raise RunFileError(f"{path}: not a dpexp run file (overrides or inputs of the wrong type)")
        return RunHeader(str(f.attrs["status"]), str(f.attrs["config"]), metrics,
                         [str(o) for o in overrides], {str(k): str(v) for k, v in inputs.items()})


def read_summary(path: str | Path) -> tuple[str, str, dict, list[str]]:
    """(status, config, metrics, overrides) of a run.h5 without reading its signals (resume, tables);
    RunFileError (one line) if it cannot be read."""
    h = read_header(path)
    return h.status, h.config, h.metrics, h.overrides


def _visit(group: h5py.Group, signals: dict, units: dict) -> None:
    for name, item in group.items():
        if isinstance(item, h5py.Dataset):
            key = item.name.lstrip("/")
            signals[key] = item[()]
            units[key] = str(item.attrs.get("units", ""))
        elif isinstance(item, h5py.Group) and name != "metrics":
            _visit(item, signals, units)


def _memory_limit() -> int:
    """Half of this machine's physical memory (bytes): no run file is read whole beyond it."""
    try:
        return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE") // 2
    except (ValueError, OSError):
        return 8 << 30


def _check_size(f: h5py.File, path: str | Path) -> None:
    sizes: list[int] = []
    f.visititems(lambda _, item: sizes.append(item.size * item.dtype.itemsize)
                 if isinstance(item, h5py.Dataset) else None)
    if sum(sizes) > _memory_limit():
        raise RunFileError(f"{path}: its datasets hold {sum(sizes) / 2**30:.1f} GiB, more than half this "
                           "machine's memory; read it with h5py directly")


def load_run(path: str | Path) -> RunResult:
    """Read a run.h5 (or the run directory holding it) back into a :class:`RunResult`.

    Raises
    ------
    RunFileError
        (a ValueError) with one line naming the file, if it is missing, truncated, not HDF5 or not a
        dpexp run file of this schema version.
    """
    path = Path(path)
    if path.is_dir():
        path = path / "run.h5"
    with _reading(path) as f:
        _check_size(f, path)
        signals: dict[str, np.ndarray] = {}
        units: dict[str, str] = {}
        _visit(f, signals, units)
        metrics = {k: float(v) if np.ndim(v) == 0 and not isinstance(v, str) else v
                   for k, v in f["metrics"].attrs.items()}
        known = {"schema_version", "dpexp_version", "config", "overrides", "seed", "status", "created"}
        attrs = {k: str(v) for k, v in f.attrs.items() if k not in known}
        attrs["created"] = str(f.attrs["created"])
        attrs["dpexp_version"] = str(f.attrs["dpexp_version"])
        overrides = json.loads(f.attrs["overrides"])
        if not isinstance(overrides, list):
            raise RunFileError(f"{path}: not a dpexp run file (overrides is not a list)")
        return RunResult(signals, units, str(f.attrs["status"]), metrics, str(f.attrs["config"]),
                         overrides, int(f.attrs["seed"]), attrs)
