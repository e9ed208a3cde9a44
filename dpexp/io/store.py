"""HDF5 run files (``run.h5``, schema version 2; version 1 files are read too) and ``metrics.json``:
atomic writes and a reader.

Every file is written atomically (dpexp.io.atomic), so a killed process never leaves a partial run file.
Version 2 files are also netCDF4 files (dpexp.io.variables: dimension scales, CF units, long names,
provenance) and are compressed by default (:data:`COMPRESSION`).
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

from dpexp.config.schema import EXECUTION_KEYS
from dpexp.io.atomic import atomic_write, disk_errno
from dpexp.io.h5writer import Filters, Writer
from dpexp.io.provenance import provenance
from dpexp.io.variables import file_units, scales, variables

SCHEMA_VERSION = 2
READABLE = (1, 2)  # the schema versions load_run reads
# store.compression: how the large datasets are stored (measured in README "Outputs")
COMPRESSION = {"none": Filters("none"), "gzip": Filters("gzip", level=4), "lzf": Filters("lzf")}
DEFAULT_COMPRESSION = "gzip"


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
    constants: list[str] = field(default_factory=list)  # signals written once (no time axis)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.signals[name]

    def to_xarray(self):
        """The run as an ``xarray.Dataset`` (dpexp.io.frames.to_xarray; needs ``dpexp[xarray]``)."""
        from dpexp.io.frames import to_xarray

        return to_xarray(self, root_attributes(self))

    def to_dataframe(self):
        """The run's time series as a ``pandas.DataFrame`` indexed by time, one column per component,
        units in ``frame.attrs["units"]`` (dpexp.io.frames.to_dataframe)."""
        from dpexp.io.frames import to_dataframe

        return to_dataframe(self)


def root_attributes(result: RunResult) -> dict:
    """The root attributes of a run file (schema version 2: the README's Outputs section), provenance
    (dpexp.io.provenance) included."""
    return {"schema_version": SCHEMA_VERSION, **provenance(), "config": result.config,
            "overrides": json.dumps(result.overrides), "seed": result.seed, "status": result.status,
            "created": datetime.now(timezone.utc).isoformat(timespec="seconds"), **result.attrs}


def metric_units(metrics: dict) -> dict[str, str]:
    """The units of ``metrics`` by name (dpexp.core.metrics.UNITS; "" for a metric it does not know)."""
    from dpexp.core.metrics import UNITS

    return {k: UNITS.get(k, "") for k in metrics}


def filters(compression: str) -> Filters:
    """The :class:`Filters` of a ``store.compression`` name (ValueError for an unknown one)."""
    if compression not in COMPRESSION:
        raise ValueError(f"store.compression: {compression!r} is not one of {', '.join(COMPRESSION)}")
    return COMPRESSION[compression]


def write_run(path: str | Path, result: RunResult, compression: str = DEFAULT_COMPRESSION) -> Path:
    """Write ``result`` to ``path`` (run.h5) atomically; metrics go to the /metrics group's attributes,
    their units to the attributes of /metrics/units.

    ``compression`` names the :data:`COMPRESSION` of the large datasets (gzip: shuffled, level 4).
    The file is written through h5py's low-level API (:class:`dpexp.io.h5writer.Writer`), several times
    faster than its high-level objects for the ~20 datasets and ~60 attributes of a run.
    A failure while writing (a full disk, say) leaves no file and no temporary, every HDF5 object
    closed, and raises OSError(errno, strerror, path) whenever the cause has an errno.
    """
    root, how = root_attributes(result), filters(compression)
    found = variables(result.signals, result.units, set(result.constants) if result.constants else None)
    dims = scales(found, result.signals)
    # the data, its strings and room for the metadata: reserved before HDF5 writes (dpexp.io.h5writer.reserve)
    reserve = sum(v.nbytes for v in result.signals.values()) + len(result.config) * 2 + (64 << 10)

    def write(tmp: Path) -> None:
        with Writer(tmp, reserve) as f:
            for key, value in root.items():
                f.attr(f.fid, key, value)
            for name, data in result.signals.items():
                f.dataset(name, data, found[name].attrs, how)
            for name, (data, _) in dims.items():
                f.dataset(name, data, {})
            f.scales({n: v.dims for n, v in found.items()},
                     {**({"time": None} if "time" in found else {}), **{n: s for n, (_, s) in dims.items()}})
            f.group("metrics", result.metrics)
            f.group("metrics/units", metric_units(result.metrics))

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


def same_experiment(stored: str, resolved: str) -> bool:
    """True if two resolved config texts (:func:`config_text`) describe one experiment: equal, or equal
    once dpexp.config.schema.EXECUTION_KEYS are set aside (a run made with another ``sim.batch`` is the
    same run, bit for bit; so is one made before that key existed)."""
    if stored == resolved:
        return True
    try:
        a, b = (yaml.safe_load(text) or {} for text in (stored, resolved))
    except yaml.YAMLError:
        return False
    for data in (a, b):
        for group, key in (k.split(".") for k in EXECUTION_KEYS):
            if isinstance(data, dict) and isinstance(data.get(group), dict):
                data[group].pop(key, None)
    return a == b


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
            or int(found) not in READABLE:
        raise RunFileError(f"{path}: schema_version {found} is not one of "
                           f"{', '.join(str(v) for v in READABLE)}")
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


def _visit(group: h5py.Group, signals: dict, units: dict, constants: list) -> None:
    """Every dataset under ``group`` but the dimension scales other than /time (schema 2) into
    ``signals`` and ``units``; those without the time axis (schema 2) named in ``constants``."""
    for name, item in group.items():
        if isinstance(item, h5py.Dataset):
            key = item.name.lstrip("/")
            if key != "time" and item.attrs.get("CLASS") == b"DIMENSION_SCALE":
                continue
            signals[key] = item[()]
            units[key] = file_units(item.attrs)
            if "DIMENSION_LIST" in item.attrs and (item.ndim == 0 or "time" not in item.dims[0]) \
                    and key != "time":
                constants.append(key)
        elif isinstance(item, h5py.Group) and name != "metrics":
            _visit(item, signals, units, constants)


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
        dpexp run file of a schema version it reads (:data:`READABLE`).
    """
    path = Path(path)
    if path.is_dir():
        path = path / "run.h5"
    with _reading(path) as f:
        _check_size(f, path)
        signals: dict[str, np.ndarray] = {}
        units: dict[str, str] = {}
        constants: list[str] = []
        _visit(f, signals, units, constants)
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
                         overrides, int(f.attrs["seed"]), attrs, constants)
