"""Resource bounds and streamed logs: estimates refuse what cannot fit; a streamed run file is the file
written whole, sample for sample."""

import subprocess
import sys
from dataclasses import replace

import h5py
import numpy as np
import pytest

from dpexp import compose
from dpexp.apps.runner import prepare, run_job
from dpexp.config import budget
from dpexp.config.validation import ConfigError, validate
from dpexp.core import batch
from dpexp.core import engine as eng
from dpexp.io.store import load_run


def _cfg(*extra):
    return compose(["sim.duration=300", "sea=state3", *extra])


@pytest.mark.parametrize("log_dt", [0.05, 0.5, 250.0])
def test_the_sink_sees_every_sample_once_in_bounded_blocks(log_dt):
    _, prob = prepare(validate(_cfg(f"sim.log_dt={log_dt}", "sim.duration=500")))
    whole = eng.integrate(prob)
    parts = []

    def sink(named):
        assert named["time"].shape[0] <= eng.BLOCK // prob.log_every + 2
        parts.append({name: data.copy() for name, data in named.items()})

    streamed = eng.integrate(prob, sink=sink)
    assert streamed.time.size == 0 and streamed.status == whole.status
    assert list(parts[0]) == list(whole.signals)
    for name, data in whole.signals.items():
        np.testing.assert_array_equal(np.concatenate([p[name] for p in parts]), data, err_msg=name)
    np.testing.assert_array_equal(streamed.acc, whole.acc)


def _plain(attrs, skip) -> dict:
    return {k: (list(v) if isinstance(v, np.ndarray) else v) for k, v in attrs.items() if k not in skip}


def _dims(ds) -> list:
    return [list(d.keys()) for d in ds.dims]


def _files_equal(a, b):
    with h5py.File(a) as fa, h5py.File(b) as fb:
        names = []
        fa.visit(names.append)
        other = []
        fb.visit(other.append)
        assert sorted(names) == sorted(other)
        for name in names:
            if isinstance(fa[name], h5py.Dataset):
                np.testing.assert_array_equal(fa[name][()], fb[name][()], err_msg=name)
            refs = ("DIMENSION_LIST", "REFERENCE_LIST")  # object references: compared as scale names
            assert _plain(fa[name].attrs, refs) == _plain(fb[name].attrs, refs) or name == "metrics"
            if isinstance(fa[name], h5py.Dataset):
                assert _dims(fa[name]) == _dims(fb[name]), name
        ra, rb = dict(fa.attrs), dict(fb.attrs)
        ra.pop("created"), rb.pop("created")
        assert ra == rb
    ma, mb = load_run(a).metrics, load_run(b).metrics
    assert ma.keys() == mb.keys()
    assert all(ma[k] == mb[k] or (np.isnan(ma[k]) and np.isnan(mb[k])) for k in ma)


@pytest.mark.parametrize("extra", [["sim.log_dt=0.05"], ["sim.log_dt=0.5", "store.compression=gzip"],
                                   ["controller=open_loop", "controller.tau=[1e9,0,0]", "sim.max_velocity=5",
                                    "sim.log_dt=0.05"]])
def test_a_streamed_run_file_equals_the_file_written_whole(tmp_path, monkeypatch, extra):
    cfg = _cfg(*extra)
    whole = run_job(cfg, tmp_path / "whole", [], False)
    monkeypatch.setattr(budget, "STREAM_BYTES", 0)
    assert budget.streams(validate(cfg))
    streamed = run_job(cfg, tmp_path / "streamed", [], False)
    assert streamed.status == whole.status and "eta" not in streamed.signals
    _files_equal(tmp_path / "whole" / "run.h5", tmp_path / "streamed" / "run.h5")
    assert not list((tmp_path / "streamed").glob(".*"))  # no temporaries left


def test_runs_that_cannot_fit_are_refused_with_the_key_to_change(monkeypatch):
    with pytest.raises(ConfigError, match=r"^sim.duration or sim.log_dt: .* of memory"):
        budget.check_resources([(validate(_cfg("sim.duration=1e7", "sim.log_dt=0.05")), 1)], streamed=False)
    typed = validate(_cfg())
    fine = replace(typed, sea=replace(typed.sea, waves=replace(typed.sea.waves, heading_step=1e-4)))
    with pytest.raises(ConfigError, match=r"^sea.waves.heading_step or sea.waves.n_freq, n_dir: .* memory"):
        budget.check_resources([(fine, 1)])
    with pytest.raises(ConfigError, match=r"^the grid's size"):
        budget.check_resources([(validate(_cfg("sim.duration=1e7")), 10_000)])
    monkeypatch.setattr(budget, "free_disk", lambda path: 1e5)
    with pytest.raises(ConfigError, match=r"^sim.duration or sim.log_dt: the runs write about .* free"):
        budget.check_resources([(validate(_cfg()), 1)])
    with pytest.raises(ConfigError, match=r"^the number of jobs"):
        budget.check_resources([(validate(_cfg()), 1)] * 100)


def test_a_streamed_run_is_bounded_where_the_whole_log_would_not_be():
    long = validate(_cfg("sim.duration=1e7", "sim.log_dt=0.05"))
    assert budget.estimate(long, streamed=False).memory > 1e11
    assert budget.estimate(long, streamed=True).memory < 1e9
    budget.check_resources([(validate(_cfg("sim.duration=1e5", "sim.log_dt=0.5")), 1)], streamed=True)


STREAM_FILL = """
import sys
from pathlib import Path
from dpexp.config import budget
from dpexp.core import batch
from dpexp import compose
from dpexp.apps import stream
budget.STREAM_BYTES = 0
if sys.argv[2] == "no-reserve":
    stream.reserve = lambda fd, n: None  # a file system that cannot reserve: HDF5 meets the full disk
from dpexp.apps.runner import run_job
try:
    run_job(compose(["sim.duration=1000", "sim.log_dt=0.05"]), Path(sys.argv[1]), [], False)
except OSError as err:
    print(err.errno, err.filename)
    sys.exit(1)
"""


@pytest.mark.parametrize("mode", ["reserve", "no-reserve"])
def test_a_full_disk_fails_a_streamed_run_cleanly(tiny, mode):
    out = subprocess.run([sys.executable, "-c", STREAM_FILL, str(tiny / "r"), mode], capture_output=True,
                         text=True, timeout=300)
    assert out.returncode == 1, (out.returncode, out.stderr[-500:])  # never a crash (-11)
    assert out.stdout.split() == ["28", str(tiny / "r" / "run.h5")]
    assert [p.name for p in (tiny / "r").iterdir()] == [".lock"] or not list((tiny / "r").iterdir())


def test_the_budget_mirrors_the_engine_constants():
    """dpexp.config.budget runs before the compiled loop is imported (the pre-check), so it keeps copies."""
    assert (budget.BLOCK, budget.NOISE_CACHE_STEPS, budget.IN_FLIGHT, budget.BATCHES_IN_FLIGHT) == (
        eng.BLOCK, eng.NOISE_CACHE_STEPS, batch.AHEAD, batch.AHEAD_BATCHES)
