"""HDF5 run files (``run.h5``, schema version 1) and ``metrics.json``: atomic writes and a reader.

Every file is written atomically (dpexp.atomic), so a killed process never leaves a partial run file.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path

import h5py
import numpy as np
import yaml
from h5py import h5a, h5d, h5f, h5g, h5p, h5s, h5t
from omegaconf import DictConfig, OmegaConf

from dpexp import __version__
from dpexp.atomic import atomic_write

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


def write_run(path: str | Path, result: RunResult, compression: str = "none") -> Path:
    """Write ``result`` to ``path`` (run.h5) atomically; metrics go to the /metrics group's attributes.

    ``compression`` "gzip" compresses the large datasets (level 4, shuffled); "none" writes them raw.
    The file is written through h5py's low-level API (:class:`_Writer`), several times faster than
    its high-level objects for the ~20 datasets and ~60 attributes of a run; h5py reads it as usual.
    """
    root = {"schema_version": SCHEMA_VERSION, "dpexp_version": __version__, "config": result.config,
            "overrides": json.dumps(result.overrides), "seed": result.seed, "status": result.status,
            "created": datetime.now(timezone.utc).isoformat(timespec="seconds"), **result.attrs}

    def write(tmp: Path) -> None:
        with _Writer(tmp) as f:
            for key, value in root.items():
                f.attr(f.fid, key, value)
            for name, data in result.signals.items():
                big = compression == "gzip" and data.ndim >= 2 and data.size > 4096
                f.dataset(name, data, {"units": result.units.get(name, "")}, gzip=big)
            f.group("metrics", result.metrics)

    return atomic_write(Path(path), write)


class _Writer:
    """A new HDF5 file written with h5py's low-level API: datasets (intermediate groups created),
    groups and attributes stored as h5py's high-level API stores them (str as variable-length UTF-8,
    Python int as int64, float as float64)."""

    _STR = h5py.string_dtype()

    def __init__(self, path: Path):
        self.fid = h5f.create(str(path).encode(), h5f.ACC_TRUNC)
        self._lcpl = h5p.create(h5p.LINK_CREATE)
        self._lcpl.set_create_intermediate_group(True)
        self._lcpl.set_char_encoding(h5t.CSET_UTF8)
        self._scalar = h5s.create(h5s.SCALAR)
        self._types: dict = {}

    def __enter__(self) -> _Writer:
        return self

    def __exit__(self, *exc) -> None:
        self.fid.close()

    def attr(self, obj, name: str, value) -> None:
        """Attribute ``name`` = ``value`` (a str or a number) on the object id ``obj``."""
        data = np.array(value, dtype=self._STR) if isinstance(value, str) else np.asarray(value)
        types = self._types.get(data.dtype)
        if types is None:
            types = self._types[data.dtype] = (h5t.py_create(data.dtype, logical=True),
                                               h5t.py_create(data.dtype))
        space = self._scalar if data.ndim == 0 else h5s.create_simple(data.shape)
        aid = h5a.create(obj, name.encode(), types[0], space)
        aid.write(data, mtype=types[1])
        aid.close()

    def dataset(self, name: str, data: np.ndarray, attrs: dict, gzip: bool = False) -> None:
        """Dataset ``name`` holding ``data`` (contiguous, or chunked, shuffled and gzip level 4)."""
        data = np.ascontiguousarray(data)
        dcpl = None
        if gzip:
            dcpl = h5p.create(h5p.DATASET_CREATE)
            dcpl.set_chunk(h5py.filters.guess_chunk(data.shape, None, data.dtype.itemsize))
            dcpl.set_shuffle()
            dcpl.set_deflate(4)
        did = h5d.create(self.fid, name.encode(), h5t.py_create(data.dtype, logical=True),
                         h5s.create_simple(data.shape), dcpl=dcpl, lcpl=self._lcpl)
        if data.size:
            did.write(h5s.ALL, h5s.ALL, data)
        for key, value in attrs.items():
            self.attr(did, key, value)
        did.close()

    def group(self, name: str, attrs: dict) -> None:
        """Group ``name`` with the given attributes."""
        gid = h5g.create(self.fid, name.encode(), lcpl=self._lcpl)
        for key, value in attrs.items():
            self.attr(gid, key, value)
        gid.close()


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


def _check_version(f: h5py.File, path: str | Path) -> None:
    found = f.attrs.get("schema_version")
    if found is None or int(found) != SCHEMA_VERSION:
        raise ValueError(f"{path}: schema_version {found} is not {SCHEMA_VERSION}")


def read_summary(path: str | Path) -> tuple[str, str, dict, list[str]]:
    """(status, config, metrics, overrides) of a run.h5 without reading its signals (resume, tables)."""
    with h5py.File(path, "r") as f:
        _check_version(f, path)
        metrics = {k: float(v) for k, v in f["metrics"].attrs.items()}
        return str(f.attrs["status"]), str(f.attrs["config"]), metrics, json.loads(f.attrs["overrides"])


def _visit(group: h5py.Group, signals: dict, units: dict) -> None:
    for name, item in group.items():
        if isinstance(item, h5py.Dataset):
            key = item.name.lstrip("/")
            signals[key] = item[()]
            units[key] = str(item.attrs.get("units", ""))
        elif name != "metrics":
            _visit(item, signals, units)


def load_run(path: str | Path) -> RunResult:
    """Read a run.h5 (or the run directory holding it) back into a :class:`RunResult`."""
    path = Path(path)
    if path.is_dir():
        path = path / "run.h5"
    with h5py.File(path, "r") as f:
        _check_version(f, path)
        signals: dict[str, np.ndarray] = {}
        units: dict[str, str] = {}
        _visit(f, signals, units)
        metrics = {k: float(v) if np.ndim(v) == 0 and not isinstance(v, str) else v
                   for k, v in f["metrics"].attrs.items()}
        known = {"schema_version", "dpexp_version", "config", "overrides", "seed", "status", "created"}
        attrs = {k: str(v) for k, v in f.attrs.items() if k not in known}
        attrs["created"] = str(f.attrs["created"])
        attrs["dpexp_version"] = str(f.attrs["dpexp_version"])
        return RunResult(signals, units, str(f.attrs["status"]), metrics, str(f.attrs["config"]),
                         json.loads(f.attrs["overrides"]), int(f.attrs["seed"]), attrs)
