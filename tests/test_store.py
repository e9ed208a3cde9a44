"""Run files: round trip, atomic replacement, schema version."""

import h5py
import numpy as np
import pytest

from dpexp.io.store import RunResult, load_run, write_run


def sample() -> RunResult:
    sig = {"time": np.arange(5.0), "eta": np.ones((5, 3)), "controller/theta": np.zeros((5, 3, 2))}
    return RunResult(sig, {"time": "s", "eta": "m, m, rad", "controller/theta": "N"}, "ok",
                     {"settling_time": float("nan"), "iae_north": 2.0}, "a: 1\n", ["x=1"], 7, {"ship": "s"})


@pytest.mark.parametrize("compression", ["none", "gzip", "lzf"])
def test_round_trip(tmp_path, compression):
    res = sample()
    res.signals["big"] = np.arange(9000.0).reshape(3000, 3)
    path = write_run(tmp_path / "run.h5", res, compression)
    with h5py.File(path) as f:
        assert f["big"].compression == (None if compression == "none" else compression)
        assert f["big"].shuffle == (compression != "none")
    back = load_run(path)
    for key, value in res.signals.items():
        np.testing.assert_array_equal(back[key], value)
        assert back.units[key] == res.units.get(key, "")
    assert back.status == "ok" and back.seed == 7 and back.overrides == ["x=1"]
    assert np.isnan(back.metrics["settling_time"]) and back.metrics["iae_north"] == 2.0
    assert back.attrs["ship"] == "s"


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    path = write_run(tmp_path / "run.h5", sample())
    bad = sample()
    bad.signals["eta"] = object()  # h5py cannot store this
    with pytest.raises((TypeError, AttributeError)):
        write_run(path, bad)
    assert load_run(path).status == "ok"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.h5"]


def test_the_default_is_gzip(tmp_path):
    res = sample()
    res.signals["big"] = np.arange(9000.0).reshape(3000, 3)
    with h5py.File(write_run(tmp_path / "run.h5", res)) as f:
        assert f["big"].compression == "gzip" and f["big"].shuffle and f["time"].compression is None


def test_other_schema_versions_are_refused(tmp_path):
    path = write_run(tmp_path / "run.h5", sample())
    with h5py.File(path, "r+") as f:
        f.attrs["schema_version"] = 99
    with pytest.raises(ValueError, match="schema_version"):
        load_run(path)


def test_a_file_larger_than_memory_is_refused_before_reading(tmp_path):
    from dpexp.io.store import RunFileError

    path = write_run(tmp_path / "run.h5", sample())
    with h5py.File(path, "r+") as f:  # 240 GB of unwritten chunks: a tiny file that would fill memory
        f.create_dataset("big", shape=(10**10, 3), dtype="f8", chunks=(4096, 3))
    assert path.stat().st_size < 1 << 20
    with pytest.raises(RunFileError, match="GiB, more than half"):
        load_run(path)
