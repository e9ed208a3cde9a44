"""Faults while writing and Ctrl-C: every HDF5 object closed, no run.h5 and no temporary left, the run
recorded as failed where anything can still be written, one line on stderr, exit codes 1, 2 and 130."""

import errno
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pandas as pd
import pytest
from h5py import h5f

from dpexp.io import h5writer
from dpexp.io.store import RunResult, load_run, write_run

ROOT = Path(__file__).resolve().parents[1]
SHORT = ["sim.duration=20", "sim.log_dt=1"]
OPEN = h5f.OBJ_FILE | h5f.OBJ_DATASET | h5f.OBJ_GROUP | h5f.OBJ_ATTR


def sample() -> RunResult:
    sig = {"time": np.arange(500.0), "eta": np.ones((500, 3)), "controller/theta": np.zeros((500, 3, 4)),
           "waves/omega": np.linspace(0.2, 2.0, 30)}
    return RunResult(sig, {"time": "s", "eta": "m, m, rad"}, "ok", {"iae_north": 2.0, "settling_time": 1.0},
                     "a: 1\n", ["x=1"], 7, {"ship": "s"})


_REAL = (h5writer.h5d, h5writer.h5a)


class _Proxy:
    """A low-level h5py id whose ``write`` raises on the fault counter's k-th write."""

    def __init__(self, real, counter):
        self.real, self.counter = real, counter

    def write(self, *args, **kw):
        self.counter["n"] += 1
        if self.counter["n"] == self.counter["k"]:
            raise self.counter["error"]
        return self.real.write(*args, **kw)

    def close(self):
        self.real.close()


def install_fault(k: int, error: BaseException | None = None) -> dict:
    """Make the k-th dataset or attribute write of dpexp.io.h5writer raise ``error`` (ENOSPC by
    default); returns the counter (how many writes were seen). Also used by the subprocesses below."""
    counter = {"n": 0, "k": k, "error": error or OSError(errno.ENOSPC, "No space left on device")}
    real_d, real_a = _REAL

    class FakeD:
        @staticmethod
        def create(*args, **kw):
            return _Proxy(real_d.create(*args, **kw), counter)

    class FakeA:
        @staticmethod
        def create(obj, *args, **kw):
            return _Proxy(real_a.create(obj.real if isinstance(obj, _Proxy) else obj, *args, **kw), counter)

    h5writer.h5d, h5writer.h5a = FakeD, FakeA
    return counter


@pytest.fixture
def faulty(monkeypatch):
    monkeypatch.setattr(h5writer, "h5d", h5writer.h5d)
    monkeypatch.setattr(h5writer, "h5a", h5writer.h5a)
    return install_fault


def writes_of_one_run(tmp_path) -> int:
    counter = install_fault(0)
    write_run(tmp_path / "count" / "run.h5", sample())
    return counter["n"]


@pytest.mark.parametrize("compression", ["none", "gzip"])
def test_a_fault_at_any_write_leaves_nothing_open_and_no_file(tmp_path, faulty, compression):
    total = writes_of_one_run(tmp_path)
    assert total > 12  # datasets and attributes
    for k in [1, 2, 3, *np.random.default_rng(0).integers(4, total + 1, 6), total]:
        faulty(int(k))
        path = tmp_path / str(k) / "run.h5"
        with pytest.raises(OSError) as info:
            write_run(path, sample(), compression)
        assert info.value.errno == errno.ENOSPC and info.value.filename == str(path)
        assert not path.parent.exists() or list(path.parent.iterdir()) == []
        assert h5f.get_obj_count(h5f.OBJ_ALL, OPEN) == 0


def test_an_hdf5_error_quoting_an_errno_is_an_oserror_naming_the_file(tmp_path, faulty):
    faulty(4, RuntimeError("Can't decrement id ref count (file write failed: errno = 122, error message"))
    with pytest.raises(OSError) as info:
        write_run(tmp_path / "run.h5", sample())
    assert info.value.errno == errno.EDQUOT and "run.h5" in str(info.value)


def test_ctrl_c_inside_the_writer_removes_the_temporary_and_keeps_the_old_file(tmp_path, faulty):
    path = write_run(tmp_path / "run.h5", sample())
    faulty(7, KeyboardInterrupt())
    with pytest.raises(KeyboardInterrupt):
        write_run(path, sample())
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.h5"]
    assert load_run(path).status == "ok" and h5f.get_obj_count(h5f.OBJ_ALL, OPEN) == 0


def test_the_writer_gives_back_what_it_reserved(tmp_path):
    path = write_run(tmp_path / "run.h5", sample())
    with h5py.File(path) as f:
        assert f["eta"].shape == (500, 3)
    assert os.stat(path).st_blocks * 512 < os.stat(path).st_size + 64 * 1024


def dpexp(*args, cwd=None, timeout=300):
    return subprocess.run([sys.executable, "-m", "dpexp.cli", *args], capture_output=True, text=True,
                          timeout=timeout, cwd=cwd)


def dpexp_with_fault(k: int, *args):
    code = (f"import sys; from tests.test_faults import install_fault; install_fault({k}); "
            "from dpexp.cli import main; sys.exit(main(sys.argv[1:]))")
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True,
                          timeout=300, cwd=ROOT)


@pytest.mark.parametrize("k", [1, 30])
def test_a_run_whose_write_fails_exits_1_with_one_line_and_is_recorded_failed(tmp_path, k):
    run_dir = tmp_path / "one"
    out = dpexp_with_fault(k, "run", *SHORT, f"hydra.run.dir={run_dir}")
    assert out.returncode == 1, out.stderr
    assert out.stderr == f"dpexp: error: cannot write {run_dir / 'run.h5'}: No space left on device\n"
    assert not (run_dir / "run.h5").exists() and not list(run_dir.rglob("*.tmp"))
    assert json.loads((run_dir / "metrics.json").read_text())["status"] == "failed"
    assert "OSError" in (run_dir / "error.txt").read_text()


def test_a_failed_write_in_a_multirun_is_a_failed_row_and_the_sweep_goes_on(tmp_path):
    sweep = tmp_path / "s"
    out = dpexp_with_fault(5, "run", "-m", *SHORT, f"hydra.sweep.dir={sweep}", "sim.seed=1,2,3")
    assert out.returncode == 0, out.stderr
    assert list(pd.read_csv(sweep / "metrics.csv")["status"]) == ["failed", "ok", "ok"]
    assert out.stderr.count("cannot write") == 1 and "Traceback" not in out.stderr
    assert not (sweep / "0" / "run.h5").exists() and not list(sweep.rglob("*.tmp"))


def test_an_unusable_output_location_is_exit_2_before_anything_is_written(tmp_path):
    (tmp_path / "file").write_text("x")
    out = dpexp("run", *SHORT, f"paths.runs={tmp_path / 'file' / 'runs'}")
    assert out.returncode == 2 and out.stderr.count("\n") == 1
    assert out.stderr.startswith("dpexp: error: paths.runs: cannot write ")
    assert "not a directory" in out.stderr
    out = dpexp("run", "-m", *SHORT, f"hydra.sweep.dir={tmp_path / 'file'}", "sim.seed=1,2")
    assert out.returncode == 2 and out.stderr.startswith("dpexp: error: hydra.sweep.dir: ")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]


# --- a real small file system (root only) ------------------------------------------------------------


def fill(mnt: Path, leave: int) -> None:
    """Fill ``mnt`` leaving about ``leave`` bytes free."""
    st = os.statvfs(mnt)
    (mnt / "filler").write_bytes(bytes(max(0, st.f_bavail * st.f_frsize - leave)))


def test_a_full_disk_fails_the_run_cleanly_and_a_multirun_goes_on(tiny, tmp_path):
    fill(tiny, 150_000)  # room for Hydra's files and the records, not for a 1000 s run file
    big = ["sim.duration=1000", f"paths.runs={tmp_path / 'elsewhere'}"]  # the budget sees that disk
    out = dpexp("run", *big, f"hydra.run.dir={tiny / 'one'}", cwd=tmp_path)
    assert out.returncode == 1, out.stderr
    assert out.stderr == "dpexp: error: cannot write mnt/one/run.h5: No space left on device\n"
    assert not (tiny / "one" / "run.h5").exists() and not list(tiny.rglob("*.tmp"))
    assert json.loads((tiny / "one" / "metrics.json").read_text())["status"] == "failed"
    out = dpexp("run", "-m", *big, f"hydra.sweep.dir={tiny / 's'}", "sim.seed=1,2", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert list(pd.read_csv(tiny / "s" / "metrics.csv")["status"]) == ["failed", "failed"]
    assert "Traceback" not in out.stderr and not list(tiny.rglob("run.h5"))


HDF5_FAULTS = """
import os, sys
from pathlib import Path
import numpy as np
from dpexp.io import h5writer
from dpexp.io.store import RunResult, write_run
h5writer._FALLOCATE = None  # no reservation: the disk fills inside HDF5's own writes
mnt, compression = Path(sys.argv[1]), sys.argv[2]
noise = np.random.default_rng(0).normal(size=(20000, 3))  # stays raw; time and eta are compressed (gzip)
sig = {"time": np.arange(20000.0), "eta": np.ones((20000, 3)), "nu": noise}
result = RunResult(sig, {}, "ok", {"a": 1.0}, "c: 1\\n" * 300, [], 1, {})
size = write_run(mnt / "r" / "run.h5", result, compression).stat().st_size
outcomes, errors = set(), []
for leave in [*range(4096, size, size // 12), *range(size - 24000, size + 8192, 1999)]:
    for p in [mnt / "filler", mnt / "r" / "run.h5"]:
        p.unlink(missing_ok=True)
    st = os.statvfs(mnt)
    (mnt / "filler").write_bytes(bytes(max(0, st.f_bavail * st.f_frsize - leave)))
    try:
        write_run(mnt / "r" / "run.h5", result, compression)
        outcomes.add("ok")
    except OSError as err:
        outcomes.add(str(err.errno))
        errors.append(err)  # kept until exit, as Hydra keeps a job's error: its frames, its ids
        assert not list((mnt / "r").iterdir()), list((mnt / "r").iterdir())
print(sorted(outcomes))
"""


@pytest.mark.parametrize("compression", ["none", "gzip"])
def test_a_disk_filling_inside_hdf5_never_crashes_the_process(tiny, compression):
    """Before the fix, HDF5's exit handler crashed the process (exit 139) after such a failure."""
    out = subprocess.run([sys.executable, "-c", HDF5_FAULTS, str(tiny), compression], capture_output=True,
                         text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip() == "['28', 'ok']"


# --- Ctrl-C -----------------------------------------------------------------------------------------


def interrupt(args: list[str], ready, cwd: Path):
    """Start ``dpexp ARGS``, wait until ``ready()``, then SIGINT its process group (as Ctrl-C does)."""
    proc = subprocess.Popen([sys.executable, "-m", "dpexp.cli", *args], cwd=cwd, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    deadline = time.time() + 120
    while not ready() and time.time() < deadline and proc.poll() is None:
        time.sleep(0.05)
    assert proc.poll() is None, proc.communicate()  # still running when interrupted
    os.killpg(proc.pid, signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    notice = "dpexp: compiling the simulation kernels"  # said once where the cache is cold (numba)
    return _shell_code(proc.returncode), "".join(ln for ln in err.splitlines(keepends=True)
                                                  if not ln.startswith(notice))


def _shell_code(returncode: int) -> int:
    """The exit status a shell reports (128 + N for a death by signal N).

    dpexp returns 130 after Ctrl-C; CPython itself turns that exit into a death by SIGINT when the
    interrupt escaped code it ran through PyRun_String (as some compiled modules do while they are
    imported): its "unhandled KeyboardInterrupt" flag sticks (bpo-1054041). A shell sees 130 both
    ways, as it should for an interrupted command."""
    return 128 - returncode if returncode < 0 else returncode


def test_ctrl_c_in_a_run_and_in_a_grid_is_one_line_and_exit_130(tmp_path):
    run_dir = tmp_path / "one"
    code, err = interrupt(["run", "sim.duration=1000000", f"hydra.run.dir={run_dir}"],
                          lambda: (run_dir / ".lock").exists(), tmp_path)
    assert (code, err) == (130, "dpexp: interrupted\n")
    assert not (run_dir / "run.h5").exists() and not list(tmp_path.rglob("*.tmp"))
    grid = tmp_path / "g"
    code, err = interrupt(["run", "grid=k1_k2", "sim.duration=10000", f"hydra.run.dir={grid}"],
                          lambda: len(list(grid.glob("*/run.h5"))) >= 3, tmp_path)
    assert (code, err) == (130, "dpexp: interrupted\n")
    assert not list(tmp_path.rglob("*.tmp"))
    for path in grid.glob("*/run.h5"):
        assert load_run(path).status == "ok"
