"""The compressed chunks of a dataset, made off the writing thread (dpexp.io.h5writer).

HDF5 runs a dataset's filters (byte shuffle, deflate) inside the write call, under h5py's lock and
Python's GIL, so a grid's files deflate on the one thread that also validates, prepares and writes every
point. :func:`deflate_chunks` produces the bytes the filter pipeline would store, chunk by chunk (the
shuffle filter's byte planes, H5Z_shuffle; then zlib's stream at the given level, H5Z_deflate's
compress2), and :func:`submit` runs it on a small thread pool: ``zlib.compress`` releases the GIL, so the
deflating overlaps with the writer's own work. The writer stores them with ``write_direct_chunk``.
"""

from __future__ import annotations

import zlib
from concurrent.futures import Future, ThreadPoolExecutor

import numpy as np

_POOL: list[ThreadPoolExecutor] = []
WORKERS = 2  # deflating threads (a process shares them between its files)


def deflate_chunks(data: np.ndarray, chunk_rows: int, shuffle: bool, level: int
                   ) -> list[tuple[tuple[int, ...], bytes]]:
    """(offset, bytes) of each chunk of ``data`` (C-contiguous), chunked by ``chunk_rows`` rows and
    whole along the other axes; a last partial chunk is padded with zeros to a whole chunk (HDF5 stores
    whole chunks and reads only the dataset's extent).

    Parameters
    ----------
    data : numpy.ndarray
        The dataset's values (numeric, at least one axis).
    chunk_rows : int
        Rows per chunk (the dataset's chunk shape is (chunk_rows, *data.shape[1:])).
    shuffle : bool
        Byte-shuffle each chunk first (HDF5's shuffle filter).
    level : int
        Deflate level, 1-9.
    """
    out = []
    zeros = (0,) * (data.ndim - 1)
    for start in range(0, data.shape[0], chunk_rows):
        block = data[start:start + chunk_rows]
        if block.shape[0] < chunk_rows:
            block = np.concatenate([block, np.zeros((chunk_rows - block.shape[0], *data.shape[1:]),
                                                    data.dtype)])
        raw = np.ascontiguousarray(block).view(np.uint8).reshape(-1, data.dtype.itemsize)
        payload = np.ascontiguousarray(raw.T) if shuffle and data.dtype.itemsize > 1 else raw
        out.append(((start, *zeros), zlib.compress(payload, level)))
    return out


def submit(data: np.ndarray, chunk_rows: int, shuffle: bool, level: int) -> Future:
    """:func:`deflate_chunks` on the pool (created on first use)."""
    if not _POOL:
        _POOL.append(ThreadPoolExecutor(WORKERS, thread_name_prefix="dpexp-deflate"))
    return _POOL[0].submit(deflate_chunks, data, chunk_rows, shuffle, level)
