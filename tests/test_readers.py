"""Robust readers: damaged run files, tables and MSS files give one line naming the file, never a traceback;
resume reuses a run only if the content of every input file it read is unchanged."""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import h5py
import numpy as np
import pandas as pd
import pytest

from dpexp.apps import reuse, sweep
from dpexp.cli import main
from dpexp.io.store import RunFileError, RunResult, load_run, read_summary, write_metrics, write_run

# on one pytest-xdist worker: its module fixtures are computed once
pytestmark = pytest.mark.xdist_group("readers")


def _result(status: str = "ok", k2: float = 1.0, config: str = "a: 1\n", inputs: dict | None = None
            ) -> RunResult:
    sig = {"time": np.arange(400.0), "eta": np.ones((400, 3)), "controller/theta": np.zeros((400, 3, 4))}
    attrs = {"ship": "s"} if inputs is None else {"ship": "s", "inputs": json.dumps(inputs)}
    return RunResult(sig, {"time": "s", "eta": "m, m, rad"}, status,
                     {"settling_time": 10.0 * k2, "mean_abs_north": 0.5 / k2}, config,
                     [f"controller.K2_scale={k2}"], 0, attrs)


def _damaged(good: bytes) -> dict[str, bytes]:
    rng = np.random.default_rng(0)
    garbled = good[:1000] + rng.bytes(len(good) - 2000) + good[-1000:]
    return {"half": good[: len(good) // 2], "random": rng.bytes(4096), "empty": b"",
            "text": b"not an HDF5 file\n", "garbled": garbled}


@pytest.fixture(scope="module")
def good_file(tmp_path_factory) -> bytes:
    return write_run(tmp_path_factory.mktemp("good") / "run.h5", _result()).read_bytes()


@pytest.mark.parametrize("kind", ["half", "random", "empty", "text", "garbled"])
def test_load_run_of_a_damaged_file_is_one_clear_error(kind: str, good_file: bytes, tmp_path: Path) -> None:
    path = tmp_path / "run.h5"
    path.write_bytes(_damaged(good_file)[kind])
    for read in (load_run, read_summary):
        with pytest.raises(RunFileError) as info:
            read(path)
        assert str(path) in str(info.value) and "\n" not in str(info.value)
        assert isinstance(info.value, ValueError)


def test_load_run_of_a_missing_or_foreign_hdf5_file(tmp_path: Path) -> None:
    with pytest.raises(RunFileError, match="no such file"):
        load_run(tmp_path / "absent.h5")
    with h5py.File(tmp_path / "other.h5", "w") as f:
        f["x"] = np.arange(3)
    with pytest.raises(RunFileError, match="not a dpexp run file"):
        load_run(tmp_path / "other.h5")
    path = write_run(tmp_path / "run.h5", _result())
    with h5py.File(path, "r+") as f:
        del f["metrics"]
        f.attrs["overrides"] = "{not json"
    with pytest.raises(RunFileError, match="missing /metrics"):
        load_run(path)


def _sweep_dir(tmp_path: Path, good: bytes) -> Path:
    """A sweep directory: job 0 good, 1 half a run.h5, 2 random bytes, 3 an empty run.h5, 4 a metrics.json
    with invalid JSON, 5 a metrics.json of the wrong shape, 6 a good metrics.json only."""
    root = tmp_path / "s"
    bad = _damaged(good)
    for job, content in enumerate([good, bad["half"], bad["random"], bad["empty"]]):
        (root / str(job)).mkdir(parents=True)
        (root / str(job) / "run.h5").write_bytes(content)
    for job, text in ((4, '{"status": "ok", "metrics": {'), (5, "[1, 2]")):
        (root / str(job)).mkdir()
        (root / str(job) / "metrics.json").write_text(text)
    (root / "1" / ".hydra").mkdir()
    (root / "1" / ".hydra" / "overrides.yaml").write_text("- controller.K2_scale=2\n")
    write_metrics(root / "6" / "metrics.json", {"settling_time": 3.0}, {}, "failed", ["x=1"])
    return root


def test_collect_gives_unreadable_rows_and_one_line_per_bad_file(tmp_path, good_file, capsys) -> None:
    root = _sweep_dir(tmp_path, good_file)
    assert main(["sweep", "collect", str(root)]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    table = pd.read_csv(root / "metrics.csv", dtype={"run_dir": str})
    assert list(table["job"]) == list(range(7))
    assert list(table["status"]) == ["ok", *["unreadable"] * 5, "failed"]
    assert list(table["run_dir"]) == [str(j) for j in range(7)]
    assert table.loc[1, "controller.K2_scale"] == 2  # from Hydra's record of the unreadable run
    assert len(err) == 5 and "Traceback" not in "".join(err)
    for line, job in zip(err, range(1, 6), strict=True):
        name = "run.h5" if job < 4 else "metrics.json"
        assert str(root / str(job) / name) in line and "unreadable" in line


def test_collect_never_blocks_on_a_fifo_and_names_odd_files(tmp_path, good_file, capsys) -> None:
    root = tmp_path / "s"
    for job in range(4):
        (root / str(job)).mkdir(parents=True)
    (root / "0" / "run.h5").write_bytes(good_file)
    os.mkfifo(root / "1" / "run.h5")  # h5py or read_text would wait for a writer forever
    os.mkfifo(root / "2" / "metrics.json")
    (root / "3" / "metrics.json").write_text("[" * 100_000 + "]" * 100_000)  # deeper than json can go
    assert main(["sweep", "collect", str(root)]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert list(pd.read_csv(root / "metrics.csv")["status"]) == ["ok", *["unreadable"] * 3]
    assert len(err) == 3 and "not a regular file" in err[0] and "not a regular file" in err[1]
    with pytest.raises(RunFileError, match="not a regular file"):
        load_run(root / "1" / "run.h5")


def test_collect_into_an_unwritable_directory_is_one_line(tmp_path, good_file, capsys, monkeypatch) -> None:
    root = _sweep_dir(tmp_path, good_file)

    def refuse(path, write):
        raise OSError(30, "Read-only file system", str(path))

    monkeypatch.setattr(sweep, "atomic_write", refuse)
    assert main(["sweep", "collect", str(root)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1] == f"dpexp: error: DIR: cannot write {root / 'metrics.csv'} (Read-only file system)"
    assert not (root / "metrics.csv").exists()


def _plot_table(root: Path) -> None:
    rows = [sweep.make_row(i, str(i), "ok", [f"controller.K2_scale={k}"], {"settling_time": 10.0 * k,
                                                                            "mean_abs_north": 1.0 / k})
            for i, k in enumerate((0.5, 1.0, 2.0))]
    rows.append(sweep.make_row(3, "3", "unreadable", ["controller.K2_scale=4.0"], {}))
    root.mkdir(parents=True, exist_ok=True)
    pd.DataFrame(rows).to_csv(root / "metrics.csv", index=False)


@pytest.mark.parametrize("content", [b"", np.random.default_rng(1).bytes(3000), b"\xff\xfe\x00garbage\n",
                                     b'a,b\n1,2\n3,4,5,6,7\n"unclosed', b"x;y;z\n1;2;3\n"])
def test_report_sweep_on_a_garbled_table_is_one_line_exit_2(content, tmp_path, capsys) -> None:
    (tmp_path / "metrics.csv").write_bytes(content)
    assert main(["report", "sweep", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "metrics.csv: cannot be read (" in err[0], err
    assert not (tmp_path / "plots").exists()


def test_report_sweep_uses_the_readable_rows(tmp_path, capsys) -> None:
    _plot_table(tmp_path)
    table = pd.read_csv(tmp_path / "metrics.csv", dtype=str)
    table.loc[2, "mean_abs_north"] = "garbage"  # one bad cell: that point is NaN, the rest is plotted
    table.to_csv(tmp_path / "metrics.csv", index=False)
    assert main(["report", "sweep", str(tmp_path), "--metric", "mean_abs_north"]) == 0
    assert (tmp_path / "plots" / "mean_abs_north.png").stat().st_size > 1000


def test_report_sweep_out_under_a_file_is_one_line(tmp_path, capsys) -> None:
    _plot_table(tmp_path)
    (tmp_path / "file").write_text("x")
    assert main(["report", "sweep", str(tmp_path), "--out", str(tmp_path / "file" / "plots")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--out" in err[0] and str(tmp_path / "file") in err[0]


def test_report_reruns_an_unreadable_case(tmp_path, capsys) -> None:
    from dpexp.apps.report import cases
    from dpexp.apps.report.main import _load

    jobs = [cases.Job(c, 0, [], "a: 1\n", tmp_path / c.key / "run.h5") for c in cases.CASES]
    for job in jobs:
        write_run(job.path, _result())
    assert all(job.reusable for job in jobs)
    jobs[1].path.write_bytes(jobs[1].path.read_bytes()[:3000])
    assert not jobs[1].reusable and "cannot be read" in capsys.readouterr().err
    ran = []
    runs = _load(jobs, run=lambda job: ran.append(job) or write_run(job.path, _result("diverged")))
    assert ran == [jobs[1]] and runs[jobs[1].case.key][0].status == "diverged"
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(jobs[1].path) in err[0] and "again" in err[0]


# ------------------------------------------------------------------ resume by content of the input files
def _resolved(hydro: Path, memory: bool = False) -> str:
    return f"ship:\n  hydro_file: {hydro}\n  fluid_memory: {str(memory).lower()}\nsim:\n  seed: 0\n"


def test_reusable_compares_the_content_of_the_input_files(tmp_path, mss_dir, capsys) -> None:
    from dpexp.physics.mss_file import file_sha256

    hydro = tmp_path / "ship.mat"
    shutil.copy(mss_dir / "supply.mat", hydro)
    resolved = _resolved(hydro)
    run_dir = tmp_path / "run"
    write_run(run_dir / "run.h5", _result(config=resolved, inputs={str(hydro.resolve()): file_sha256(hydro)}))
    assert reuse.reusable(run_dir, resolved) is not None
    stat = hydro.stat()
    shutil.copy(mss_dir / "semisub.mat", hydro)  # other content at the same path, mtime set back
    os.utime(hydro, ns=(stat.st_atime_ns, stat.st_mtime_ns))
    assert reuse.reusable(run_dir, resolved) is None
    assert str(hydro) in capsys.readouterr().err
    # a file written before inputs were recorded, with a hydro file: not reused
    write_run(run_dir / "run.h5", _result(config=resolved))
    assert reuse.reusable(run_dir, resolved) is None
    # without a hydro file, an old file without inputs is still reused
    write_run(run_dir / "run.h5", _result(config="ship:\n  hydro_file: null\n"))
    assert reuse.reusable(run_dir, "ship:\n  hydro_file: null\n") is not None


def test_fluid_memory_fit_is_an_input_and_hashes_are_cached(tmp_path, mss_dir, monkeypatch) -> None:
    from dpexp.physics import mss_file

    for name in ("supply.mat", "supplyABC.mat"):
        shutil.copy(mss_dir / name, tmp_path / name)
    hydro, abc = (tmp_path / "supply.mat").resolve(), (tmp_path / "supplyABC.mat").resolve()
    resolved = _resolved(hydro, memory=True)
    inputs = {str(hydro): mss_file.file_sha256(hydro), str(abc): mss_file.file_sha256(abc)}
    calls = []
    real = mss_file.hashlib.sha256
    monkeypatch.setattr(mss_file.hashlib, "sha256", lambda: calls.append(1) or real())
    assert all(reuse.inputs_unchanged(inputs, resolved) for _ in range(64)) and not calls
    abc.write_bytes((mss_dir / "semisubABC.mat").read_bytes())
    assert not reuse.inputs_unchanged(inputs, resolved) and len(calls) == 1
    assert not reuse.inputs_unchanged({str(hydro): inputs[str(hydro)]}, resolved)  # the fit not recorded


def test_hydro_cache_reads_a_file_changed_in_place(tmp_path, mss_dir) -> None:
    from dpexp.apps.runner import hydro_db

    hydro = tmp_path / "ship.mat"
    shutil.copy(mss_dir / "supply.mat", hydro)
    first = hydro_db(str(hydro))
    assert hydro_db(str(hydro)) is first
    stat = hydro.stat()
    shutil.copy(mss_dir / "semisub.mat", hydro)
    os.utime(hydro, ns=(stat.st_atime_ns, stat.st_mtime_ns))
    second = hydro_db(str(hydro))
    assert second.sha256 != first.sha256 and second.headings.size == 36 and second.freqs.size == 31


@pytest.mark.slow
def test_a_run_is_rerun_after_its_hydro_file_changed(tmp_path, mss_dir) -> None:
    import subprocess
    import sys

    hydro = tmp_path / "ship.mat"
    shutil.copy(mss_dir / "supply.mat", hydro)
    args = [sys.executable, "-m", "dpexp.cli", "run", "sim.duration=5", "sea=state3",
            f"ship.hydro_file={hydro}", f"hydra.run.dir={tmp_path / 'run'}"]

    def run() -> str:
        out = subprocess.run(args, capture_output=True, text=True, timeout=300, cwd=tmp_path)
        assert out.returncode == 0, out.stderr
        return out.stdout

    assert "(reused)" not in run()
    with h5py.File(tmp_path / "run" / "run.h5") as f:
        assert list(json.loads(f.attrs["inputs"])) == [str(hydro.resolve())]
    assert "(reused)" in run()
    shutil.copy(mss_dir / "semisub.mat", hydro)
    assert "(reused)" not in run()
    assert "(reused)" in run()
    real = tmp_path / "run" / "run.h5"  # a real run file cut in half: one clear error, then run again
    real.write_bytes(real.read_bytes()[: real.stat().st_size // 2])
    with pytest.raises(RunFileError, match="truncated"):
        load_run(real)
    assert "(reused)" not in run()
    assert load_run(real).status == "ok"


# ------------------------------------------------------------------ damaged MSS files: simulate and import
def _edit_mat(src: Path, dst: Path, edit) -> Path:
    """A copy of an MSS file with ``edit(vessel)`` applied to its struct (scipy.io round trip)."""
    import scipy.io

    data = {k: v for k, v in scipy.io.loadmat(src, squeeze_me=False, struct_as_record=True).items()
            if not k.startswith("__")}
    edit(data["vessel"][0, 0])
    scipy.io.savemat(dst, data)
    return dst


def _nan_rao(v) -> None:
    v["motionRAO"][0, 0]["amp"][0, 1][3, 4, 0] = np.nan


def _inf_drift(v) -> None:
    v["driftfrc"][0, 0]["amp"][0, 2][0, 0, 0] = np.inf


def _neg_lpp(v) -> None:
    v["main"][0, 0]["Lpp"] = np.array([[-82.8]])


def _zero_mass(v) -> None:
    v["main"][0, 0]["m"] = np.array([[0.0]])


def _nan_draught(v) -> None:
    v["main"][0, 0]["T"] = np.array([[np.nan]])


@pytest.mark.parametrize(("edit", "field"), [(_nan_rao, "vessel.motionRAO.amp{2}"),
                                             (_inf_drift, "vessel.driftfrc.amp{3}"),
                                             (_neg_lpp, "vessel.main.Lpp"), (_zero_mass, "vessel.main.m"),
                                             (_nan_draught, "vessel.main.T")])
def test_import_mss_refuses_non_finite_or_non_positive_values(edit, field, tmp_path, mss_dir, capsys) -> None:
    path = _edit_mat(mss_dir / "supply.mat", tmp_path / "bad.mat", edit)
    assert main(["ship", "import-mss", str(path), "--name", "bad", "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and field in err[0] and str(path) in err[0], err
    assert not (tmp_path / "out").exists()


def test_import_mss_never_replaces_a_built_in_ship(tmp_path, mss_dir, capsys, monkeypatch) -> None:
    from dpexp.apps.ship_import import SHIP_DIR, builtin_ships

    assert {"supply", "semisub", "supply76"} <= set(builtin_ships())
    before = {p: p.read_bytes() for p in SHIP_DIR.glob("*.yaml")}
    monkeypatch.chdir(tmp_path)
    for out in (SHIP_DIR, tmp_path / "conf" / "ship"):
        for name in ("supply", "semisub", "supply76"):
            code = main(["ship", "import-mss", str(mss_dir / "supply.mat"), "--name", name, "--force",
                         "--out", str(out)])
            err = capsys.readouterr().err.strip().splitlines()
            assert code == 2 and len(err) == 1 and "built-in" in err[0] and name in err[0]
    assert {p: p.read_bytes() for p in SHIP_DIR.glob("*.yaml")} == before
    assert not (tmp_path / "conf").exists()


def test_import_mss_unusable_out_is_one_line(tmp_path, mss_dir, capsys, monkeypatch) -> None:
    from dpexp.apps import ship_import

    src = str(mss_dir / "supply.mat")
    (tmp_path / "file").write_text("x")
    cases = {str(tmp_path / "file"): "is not a directory", str(tmp_path / "file" / "ship"): "which is a file"}
    for out, cause in cases.items():
        assert main(["ship", "import-mss", src, "--name", "a", "--out", out]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("dpexp: error: --out: ") and cause in err[0], err
    real = os.access
    monkeypatch.setattr(os, "access", lambda p, mode: False if str(p) == str(tmp_path) else real(p, mode))
    assert main(["ship", "import-mss", src, "--name", "a", "--out", str(tmp_path / "new")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no permission" in err[0] and str(tmp_path) in err[0]
    monkeypatch.undo()
    for errno, text in ((13, "Permission denied"), (30, "Read-only file system"), (28, "No space left")):
        def refuse(path, write, errno=errno, text=text):
            raise OSError(errno, text, str(path))

        monkeypatch.setattr(ship_import, "atomic_write", refuse)
        assert main(["ship", "import-mss", src, "--name", "a", "--out", str(tmp_path / "o")]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and text in err[0] and str(tmp_path / "o" / "a.yaml") in err[0], err
    assert not list((tmp_path / "o").glob("*")) if (tmp_path / "o").exists() else True


def _damaged_hydro(tmp_path: Path, mss_dir: Path) -> dict[str, tuple[Path, bool]]:
    data = (mss_dir / "supply.mat").read_bytes()
    files = {"half": data[: len(data) // 2], "random": np.random.default_rng(2).bytes(5000), "empty": b""}
    out = {}
    for name, content in files.items():
        (tmp_path / f"{name}.mat").write_bytes(content)
        out[name] = (tmp_path / f"{name}.mat", False)
    (tmp_path / "fm").mkdir()
    shutil.copy(mss_dir / "supply.mat", tmp_path / "fm" / "supply.mat")
    (tmp_path / "fm" / "supplyABC.mat").write_bytes((mss_dir / "supplyABC.mat").read_bytes()[:600])
    out["abc"] = (tmp_path / "fm" / "supply.mat", True)
    out["nan"] = (_edit_mat(mss_dir / "supply.mat", tmp_path / "nan.mat", _nan_rao), False)
    return out


def test_simulate_on_a_damaged_hydro_file_raises_config_error(tmp_path, mss_dir) -> None:
    import dpexp
    from dpexp.config.validation import ConfigError

    for name, (path, memory) in _damaged_hydro(tmp_path, mss_dir).items():
        cfg = dpexp.compose(["sim.duration=5", "sea=state3", f"ship.hydro_file={path}",
                             f"ship.fluid_memory={str(memory).lower()}"])
        with pytest.raises(ConfigError) as info:
            dpexp.simulate(cfg)
        text = str(info.value)
        assert text.startswith("ship.hydro_file: ") and "\n" not in text, (name, text)
        assert str(path.parent) in text, (name, text)


def _flat_freqs(v) -> None:
    v["freqs"][0, 3] = v["freqs"][0, 2]


def _short_grid(v) -> None:
    v["motionRAO"][0, 0]["amp"][0, 0] = v["motionRAO"][0, 0]["amp"][0, 0][:10]


def _text_table(v) -> None:
    v["MRB"] = np.array(["heavy"])


@pytest.mark.parametrize(("edit", "needle"), [(_flat_freqs, "vessel.freqs must be strictly increasing"),
                                              (_short_grid, "vessel.motionRAO.amp{1} has shape 10x36"),
                                              (_text_table, "vessel.MRB is missing or not numeric")])
def test_load_mss_names_the_bad_field(edit, needle, tmp_path, mss_dir) -> None:
    from dpexp.physics.hydro import load_mss
    from dpexp.physics.mss_file import HydroFileError

    path = _edit_mat(mss_dir / "supply.mat", tmp_path / "bad.mat", edit)
    with pytest.raises(HydroFileError, match=r"^" + str(path).replace(".", r"\.")) as info:
        load_mss(path)
    assert needle in str(info.value) and "\n" not in str(info.value)


def test_wave_field_cache_follows_the_hydro_file_content(tmp_path, mss_dir) -> None:
    import dpexp
    from dpexp.apps import runner
    from dpexp.config.validation import validate

    hydro = tmp_path / "ship.mat"
    shutil.copy(mss_dir / "supply.mat", hydro)
    cfg = validate(dpexp.compose(["sea=state3", f"ship.hydro_file={hydro}", "sim.duration=5"]))
    first, _ = runner.wave_field(cfg)
    assert runner.wave_field(cfg)[0] is first
    shutil.copy(mss_dir / "semisub.mat", hydro)
    assert runner.wave_field(cfg)[0] is not first
