"""A new HDF5 run file written with h5py's low-level API, safe on every error path (dpexp.io.store.write_run).

h5py's high-level objects cost several times more for the ~20 datasets and ~60 attributes of a run;
the file holds exactly what they would write, and h5py reads it as usual.
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import os
import zlib
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np
from h5py import h5a, h5d, h5ds, h5f, h5g, h5p, h5s, h5t

from dpexp.io import chunks

_open_dataset = h5d.open  # the real one, whatever a test puts in place of h5d


@dataclass(frozen=True)
class Filters:
    """How a large dataset is stored: ``method`` "gzip" (deflate, ``level`` 1-9), "lzf" (h5py's own:
    fast, but unreadable without h5py) or "none" (contiguous); byte ``shuffle`` first; chunks of
    ``chunk_rows`` rows (whole rows of the other axes).

    Only what pays is compressed (:meth:`applies`): a dataset of at least ``min_bytes`` whose sample
    (``SAMPLE`` elements spread over the whole dataset, shuffled, deflated at level 1) shrinks by
    ``min_gain`` or more. Logged noisy signals gain 1.1-1.5x for the full cost of compressing them;
    slowly varying ones (the NN weights, time) 30-60x for little.
    """

    method: str = "none"
    level: int = 1
    shuffle: bool = True
    chunk_rows: int = 4096
    min_bytes: int = 4096
    min_gain: float = 2.0

    SAMPLE = 512

    def applies(self, data: np.ndarray) -> bool:
        """Whether ``data`` is to be stored chunked and compressed."""
        if self.method == "none" or data.ndim < 1 or data.nbytes < self.min_bytes \
                or data.dtype.kind not in "fiu":
            return False
        flat = data.reshape(-1)
        sample = np.ascontiguousarray(flat[::max(1, flat.size // self.SAMPLE)][:self.SAMPLE])
        raw = sample.view(np.uint8).reshape(-1, sample.dtype.itemsize)
        packed = raw.T.tobytes() if self.shuffle else raw.tobytes()
        return len(zlib.compress(packed, 1)) * self.min_gain <= len(packed)

    def dcpl(self, shape: tuple):
        """The dataset-creation property list for a dataset of ``shape``."""
        dcpl = h5p.create(h5p.DATASET_CREATE)
        dcpl.set_chunk((max(1, min(self.chunk_rows, shape[0] or 1)), *shape[1:]))
        if self.shuffle:
            dcpl.set_shuffle()
        if self.method == "gzip":
            dcpl.set_deflate(self.level)
        elif self.method == "lzf":
            dcpl.set_filter(h5py.h5z.FILTER_LZF, h5py.h5z.FLAG_OPTIONAL)
        return dcpl


class Writer:
    """A new HDF5 file written with h5py's low-level API: datasets (intermediate groups created),
    groups and attributes stored as h5py's high-level API stores them (str as variable-length UTF-8,
    Python int as int64, float as float64).

    Safe on every error path. HDF5 frees an object whose close fails (a flush meeting a full disk)
    but keeps its id, and closing that id again (at the latest in HDF5's exit handler) crashes the
    process. So raw data go straight to the file in each write call (no sieve buffer, no chunk
    cache), the file is flushed before it is closed, and once any call has failed, HDF5's file
    descriptor is pointed at an in-memory file (:func:`abandon`): the closes that follow cannot
    fail, and every id is closed, innermost first, before the error goes on.
    """

    _STR = h5py.string_dtype()
    _FAPL = h5p.create(h5p.FILE_ACCESS)
    _FAPL.set_sieve_buf_size(0)
    _FAPL.set_cache(0, 0, 0, 0.75)  # no raw-data chunk cache: chunks are written by the write call

    def __init__(self, path: Path, size: int = 0):
        self.path = path
        self.fid = h5f.create(str(path).encode(), h5f.ACC_TRUNC, fapl=self._FAPL)
        self._abandoned = False
        try:
            reserve(self.fid.get_vfd_handle(), size)
        except BaseException:
            self._close_abandoned()
            raise
        self._lcpl = h5p.create(h5p.LINK_CREATE)
        self._lcpl.set_create_intermediate_group(True)
        self._lcpl.set_char_encoding(h5t.CSET_UTF8)
        self._scalar = h5s.create(h5s.SCALAR)
        self._types: dict = {}
        self._pending: list = []  # (dataset name, Future of its deflated chunks: dpexp.io.chunks)

    def __enter__(self) -> Writer:
        return self

    def __exit__(self, kind, err, tb) -> None:
        if kind is not None:
            self._close_abandoned()
            return
        try:
            self._store_pending()
            h5f.flush(self.fid)
        except BaseException:
            self._close_abandoned()
            raise
        self.fid.close()
        os.truncate(self.path, os.stat(self.path).st_size)  # give back what was reserved beyond the end

    def _store_pending(self) -> None:
        """Write the deflated chunks of the datasets :meth:`dataset` left to the pool."""
        while self._pending:
            name, future = self._pending.pop(0)
            did = _open_dataset(self.fid, name.encode())
            with self._closing(did):
                for offset, payload in future.result():
                    did.write_direct_chunk(offset, payload)

    def _abandon(self) -> None:
        if not self._abandoned:
            self._abandoned = True
            abandon(self.fid)

    def _close_abandoned(self) -> None:
        self._abandon()
        with contextlib.suppress(Exception):  # after a failed flush HDF5 frees the file, reports failure
            self.fid.close()

    def attr(self, obj, name: str, value) -> None:
        """Attribute ``name`` = ``value`` (a str, a list of str or a number) on the object id ``obj``."""
        text = isinstance(value, str) or (isinstance(value, list) and all(isinstance(v, str) for v in value))
        data = np.array(value, dtype=self._STR) if text else np.asarray(value)
        types = self._types.get(data.dtype)
        if types is None:
            types = self._types[data.dtype] = (h5t.py_create(data.dtype, logical=True),
                                               h5t.py_create(data.dtype))
        space = self._scalar if data.ndim == 0 else h5s.create_simple(data.shape)
        aid = h5a.create(obj, name.encode(), types[0], space)
        try:
            aid.write(data, mtype=types[1])
        except BaseException:
            self._abandon()
            raise
        finally:
            aid.close()

    def dataset(self, name: str, data: np.ndarray, attrs: dict, filters: Filters | None = None) -> None:
        """Dataset ``name`` holding ``data`` (str labels as variable-length UTF-8), contiguous or, where
        ``filters`` apply to it, chunked and compressed."""
        text = data.dtype == object
        data = np.array(data.tolist(), dtype=self._STR) if text else np.ascontiguousarray(data)
        dcpl = filters.dcpl(data.shape) if filters is not None and filters.applies(data) else None
        did = h5d.create(self.fid, name.encode(), h5t.py_create(data.dtype, logical=True),
                         h5s.create_simple(data.shape), dcpl=dcpl, lcpl=self._lcpl)
        with self._closing(did):
            if dcpl is not None and filters.method == "gzip":  # deflated off this thread, stored at exit
                rows = dcpl.get_chunk()[0]
                self._pending.append((name, chunks.submit(data, rows, filters.shuffle, filters.level)))
            elif data.size:
                did.write(h5s.ALL, h5s.ALL, data, mtype=h5t.py_create(data.dtype))
            for key, value in attrs.items():
                self.attr(did, key, value)

    def group(self, name: str, attrs: dict) -> None:
        """Group ``name`` with the given attributes."""
        gid = h5g.create(self.fid, name.encode(), lcpl=self._lcpl)
        with self._closing(gid):
            for key, value in attrs.items():
                self.attr(gid, key, value)

    def scales(self, dims: dict[str, tuple[str, ...]], scales: dict[str, str | None]) -> None:
        """Make each dataset of ``scales`` a dimension scale (its NAME: the given one or its own) and
        attach them: ``dims`` maps a dataset to its dimension names, one per axis
        (:func:`attach_scales`)."""
        attach_scales(self.fid, dims, scales, self._abandon)

    @contextlib.contextmanager
    def _closing(self, oid):
        """Close the object id ``oid`` after the block; a failure inside first abandons the file's
        descriptor (so neither this close nor the file's can fail half-way)."""
        try:
            yield
        except BaseException:
            self._abandon()
            raise
        finally:
            oid.close()


def attach_scales(fid, dims: dict[str, tuple[str, ...]], scales: dict[str, str | None],
                  on_error=None) -> None:
    """Make each dataset named in ``scales`` of the open file ``fid`` (a low-level FileID) a dimension
    scale, NAME as given (None: its own name), and attach to axis i of every dataset of ``dims`` the
    scale named ``dims[name][i]``: netCDF4's dimensions, as h5netcdf and the netCDF library read them.
    On an error ``on_error()`` is called before any id is closed (:meth:`Writer._abandon`)."""
    opened: dict = {}
    other = []
    try:
        for name, label in scales.items():
            opened[name] = _open_dataset(fid, name.encode())
            h5ds.set_scale(opened[name], (label or name).encode())
        for name, names in dims.items():
            if name in scales:
                continue
            other.append(_open_dataset(fid, name.encode()))
            for axis, dim in enumerate(names):
                h5ds.attach_scale(other[-1], opened[dim], axis)
            other.pop().close()
    except BaseException:
        if on_error is not None:
            on_error()
        raise
    finally:
        for oid in [*other, *opened.values()]:
            oid.close()


def abandon(fid) -> None:
    """Point the descriptor of the open HDF5 file ``fid`` (h5py FileID, sec2 driver) at an in-memory
    file, so that HDF5's further writes to it, and so its closes, cannot fail: call it once a write
    has failed, before anything is closed; the file itself is to be removed anyway."""
    fd = fid.get_vfd_handle()
    mem = os.memfd_create("dpexp-abandoned") if hasattr(os, "memfd_create") else \
        os.open(os.devnull, os.O_RDWR)
    try:
        os.dup2(mem, fd)
    finally:
        os.close(mem)


def reserve(fd: int, size: int) -> None:
    """Reserve ``size`` bytes of disk for the file open as ``fd`` without changing its length (Linux
    fallocate with FALLOC_FL_KEEP_SIZE), so that a full disk or quota shows here, as an OSError,
    before HDF5 writes; a no-op where the system or the file system cannot reserve."""
    if size <= 0 or _FALLOCATE is None:
        return
    if _FALLOCATE(fd, 1, 0, size) != 0:
        code = ctypes.get_errno()
        if code not in (errno.EOPNOTSUPP, errno.ENOSYS, errno.EINVAL):
            raise OSError(code, os.strerror(code))


def _fallocate():
    try:
        fn = ctypes.CDLL(None, use_errno=True).fallocate
    except (OSError, AttributeError):
        return None
    fn.argtypes = [ctypes.c_int, ctypes.c_int, ctypes.c_int64, ctypes.c_int64]
    fn.restype = ctypes.c_int
    return fn


_FALLOCATE = _fallocate()
