"""Long runs streamed to their run file block by block, so a run's memory stays bounded whatever its
duration (dpexp.config.budget decides which runs stream).

The engine hands each block's samples to a sink (dpexp.core.engine.integrate), which appends them to
resizable, chunked datasets of a temporary run file; the file is renamed onto ``run.h5`` only when it is
complete (dpexp.io.atomic), and holds the same datasets, attributes and metrics as a file written whole
(dpexp.io.store.write_run), which a test checks. Before the first sample, the file's final size is reserved
on disk (dpexp.io.h5writer.reserve, where the file system supports it), so a disk that cannot hold the run
fails there; where it cannot reserve, a disk that fills inside HDF5 fails cleanly too (see _write).
"""

from __future__ import annotations

import contextlib
from dataclasses import replace
from pathlib import Path

import h5py
import numpy as np

from dpexp.config.budget import log_bytes
from dpexp.config.schema import Config
from dpexp.core import engine as eng
from dpexp.core.signals import units
from dpexp.io.atomic import atomic_write
from dpexp.io.h5writer import Filters, abandon, attach_scales, reserve
from dpexp.io.store import RunResult, filters, metric_units, root_attributes
from dpexp.io.variables import describe, scales, variables

CHUNK_ROWS = 1024  # samples per HDF5 chunk of a streamed dataset


class _Appender:
    """Appends each block's named time series (dpexp.core.signals, as dpexp.apps.runner.signals keeps
    them) to the open file."""

    def __init__(self, f: h5py.File, cfg: Config, prob, how: Filters):
        self.f, self.cfg, self.prob = f, cfg, prob
        self.how = replace(how, min_bytes=0)  # a dataset is compressed if its first block's sample pays
        self.filters = {} if how.method == "none" else {
            "compression": how.method, "shuffle": how.shuffle,
            **({"compression_opts": how.level} if how.method == "gzip" else {})}
        self.units = units(prob)
        self.names: set[str] = set()
        act = prob.actuator
        self.peak_of = {} if act.ideal else dict(getattr(act.component.module, "PEAKS", {}))
        self.peaks: dict[str, float] = {}  # the actuator stage's PEAKS over the samples streamed

    def __call__(self, named: dict[str, np.ndarray]) -> None:
        from dpexp.apps.runner import signals

        for name, data in signals(self.cfg, self.prob, named).items():
            if name in named:
                self._append(name, data)
        for metric, sig in self.peak_of.items():
            data = named.get(f"actuators/{sig}")
            if data is not None and data.size:
                self.peaks[metric] = max(self.peaks.get(metric, -np.inf), float(np.max(data)))

    def _append(self, name: str, data: np.ndarray) -> None:
        if name not in self.names:
            rest = data.shape[1:]
            ds = self.f.create_dataset(name, shape=(0, *rest), maxshape=(None, *rest), dtype=data.dtype,
                                       chunks=(CHUNK_ROWS, *rest),
                                       **(self.filters if self.how.applies(data) else {}))
            for key, value in describe(name, data.shape, self.units.get(name, ""), True).attrs.items():
                ds.attrs[key] = value
            self.names.add(name)
        ds = self.f[name]
        n = ds.shape[0]
        ds.resize(n + data.shape[0], axis=0)
        ds[n:] = data


def _write(tmp: Path, cfg: Config, prob, resolved: str, overrides: list[str], progress, out: dict) -> None:
    """The streamed run file at ``tmp``; after any failure HDF5's descriptor is pointed at memory
    (dpexp.io.h5writer.abandon) before the file is closed, so no close can fail half-way (a failed close
    of an HDF5 file crashes the process at exit)."""
    f = h5py.File(tmp, "w", rdcc_nbytes=0)  # no chunk cache: every append goes to disk at once
    try:
        reserve(f.id.get_vfd_handle(), int(log_bytes(cfg)[1]) + 2**20)
        _fill(f, cfg, prob, resolved, overrides, progress, out)
        f.flush()
    except BaseException:
        abandon(f.id)
        with contextlib.suppress(Exception):
            f.close()
        raise
    f.close()


def _fill(f: h5py.File, cfg: Config, prob, resolved: str, overrides: list[str], progress, out: dict) -> None:
    from dpexp.apps.runner import finish

    sink = _Appender(f, cfg, prob, filters(cfg.store.compression))
    traj = eng.integrate(prob, progress, sink=sink)
    result = finish(cfg, prob, traj, resolved, overrides)
    result.metrics.update(sink.peaks)  # finish saw no samples: the sink's maxima
    for key, value in root_attributes(result).items():
        f.attrs[key] = value
    series = set(traj.signals)  # (without samples: they are in the file)
    for name, data in result.signals.items():
        if name not in sink.names and name not in series:
            ds = f.create_dataset(name, data=data)
            for key, value in describe(name, data.shape, result.units.get(name, ""), False).attrs.items():
                ds.attrs[key] = value
    _describe(f, result)
    group = f.create_group("metrics")
    for key, value in result.metrics.items():
        group.attrs[key] = value
    units_group = group.create_group("units")
    for key, value in metric_units(result.metrics).items():
        units_group.attrs[key] = value
    static = {n: d for n, d in result.signals.items() if n not in series}
    out["result"] = replace(result, signals=static)


def _describe(f: h5py.File, result: RunResult) -> None:
    """The dimension scales of the finished file, as dpexp.io.store.write_run makes them."""
    names = [name for name in result.signals if name in f]
    found = variables({n: f[n] for n in names}, result.units, set(result.constants))
    dims = scales(found, {n: f[n] for n in names})
    for name, (data, _) in dims.items():
        f.create_dataset(name, data=data.tolist() if data.dtype == object else data,
                         dtype=h5py.string_dtype() if data.dtype == object else data.dtype)
    attach_scales(f.id, {n: v.dims for n, v in found.items()},
                  {**({"time": None} if "time" in found else {}), **{n: s for n, (_, s) in dims.items()}},
                  lambda: abandon(f.id))


def run_streamed(cfg: Config, path: Path, resolved: str, overrides: list[str],
                 progress=None) -> RunResult:
    """Simulate validated ``cfg`` with its log streamed to ``path`` (run.h5, atomic); returns the run's
    result without its time series (they are in the file: dpexp.load_run reads them)."""
    from dpexp.apps.runner import prepare

    eff, prob = prepare(cfg)
    out: dict = {}
    atomic_write(path, lambda tmp: _write(tmp, eff, prob, resolved, overrides, progress, out))
    return out["result"]
