"""Chunks deflated off the writing thread are the bytes HDF5's own filters store, and read back exactly."""

from __future__ import annotations

import h5py
import numpy as np
import pytest

from dpexp.io.chunks import deflate_chunks
from dpexp.io.h5writer import Filters, Writer


@pytest.mark.parametrize(("shape", "rows", "dtype"), [((2001, 3), 4096, "f8"), ((10000, 3, 20), 4096, "f8"),
                                                      ((9000,), 4096, "i8"), ((5000, 2), 1000, "u1")])
def test_the_chunks_are_what_hdf5s_shuffle_and_deflate_store(tmp_path, shape, rows, dtype):
    rng = np.random.default_rng(7)
    data = np.cumsum(rng.integers(0, 3, size=shape), axis=0).astype(dtype)  # slowly varying: compresses
    ours = deflate_chunks(data, min(rows, shape[0]), shuffle=True, level=1)
    with h5py.File(tmp_path / "ref.h5", "w") as f:
        ds = f.create_dataset("x", data=data, chunks=(min(rows, shape[0]), *shape[1:]), shuffle=True,
                              compression="gzip", compression_opts=1)
        theirs = [ds.id.read_direct_chunk(offset) for offset, _ in ours]
    assert [payload for _, payload in ours] == [payload for _, payload in theirs]
    assert all(mask == 0 for mask, _ in theirs)


def test_a_file_written_with_pooled_deflate_reads_back_exactly(tmp_path):
    rng = np.random.default_rng(3)
    steps = np.floor(np.arange(6000) / 50.0)[:, None, None] * rng.integers(1, 9, size=(1, 3, 20)) / 4
    slow = np.ascontiguousarray(steps)  # piecewise constant, short mantissas: it pays
    noisy = rng.normal(size=(6000, 3))
    filters = Filters(method="gzip", chunk_rows=4096)
    with Writer(tmp_path / "run.h5") as w:
        w.dataset("slow", slow, {"units": "N"}, filters)
        w.dataset("noisy", noisy, {}, filters)
    with h5py.File(tmp_path / "run.h5") as f:
        assert f["slow"].compression == "gzip" and f["slow"].shuffle and f["slow"].chunks == (4096, 3, 20)
        assert f["noisy"].compression is None  # noise does not pay: contiguous
        np.testing.assert_array_equal(f["slow"][...], slow)
        np.testing.assert_array_equal(f["noisy"][...], noisy)
        assert f["slow"].attrs["units"] == "N"
