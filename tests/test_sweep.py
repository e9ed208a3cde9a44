"""Sweeps: the table, resume, crash safety, batched grids, launchers."""

import os
import signal
import subprocess
import sys
import time

import h5py
import pandas as pd
import pytest

from dpexp.apps.sweep import collect
from dpexp.cli import main

SHORT = ["sim.duration=20", "sim.log_dt=1"]


def dpexp(*args, timeout=600, **kw):
    return subprocess.run([sys.executable, "-m", "dpexp.cli", *args], capture_output=True, text=True,
                          timeout=timeout, **kw)


def test_multirun_writes_one_row_per_job_and_resumes(tmp_path):
    sweep = tmp_path / "s"
    args = ["run", "-m", *SHORT, f"hydra.sweep.dir={sweep}", "controller.K2_scale=0.5,1,2",
            "controller=proposed,baseline"]
    out = dpexp(*args)
    assert out.returncode == 0, out.stderr
    table = pd.read_csv(sweep / "metrics.csv")
    assert len(table) == 6 and list(table["job"]) == list(range(6))
    assert set(table["status"]) == {"ok"} and "controller.K2_scale" in table
    mtimes = {p: p.stat().st_mtime_ns for p in sweep.glob("*/run.h5")}
    again = dpexp(*args)
    assert again.returncode == 0 and again.stdout.count("(reused)") == 6
    assert {p: p.stat().st_mtime_ns for p in sweep.glob("*/run.h5")} == mtimes
    assert pd.read_csv(sweep / "metrics.csv").equals(table)


def test_collect_rebuilds_the_table_from_run_files(tmp_path):
    sweep = tmp_path / "s"
    assert dpexp("run", "-m", *SHORT, f"hydra.sweep.dir={sweep}", "sim.seed=0,1").returncode == 0
    before = (sweep / "metrics.csv").read_text()
    (sweep / "metrics.csv").unlink()
    collect(sweep)
    assert (sweep / "metrics.csv").read_text() == before


def test_a_diverged_run_is_a_row_and_the_sweep_exits_0(tmp_path):
    sweep = tmp_path / "s"
    out = dpexp("run", "-m", *SHORT, f"hydra.sweep.dir={sweep}", "controller=open_loop",
                "controller.tau=[0,0,0],[1e9,0,0]", "sim.max_velocity=5")
    assert out.returncode == 0, out.stderr
    table = pd.read_csv(sweep / "metrics.csv")
    assert list(table["status"]) == ["ok", "diverged"]


def test_bad_sweep_params_stop_before_any_job(tmp_path, capsys):
    sweep = tmp_path / "s"
    code = main(["run", "-m", f"hydra.sweep.dir={sweep}", "controller.K2_scale=1,-1"])
    assert code == 2 and "controller.K2_scale" in capsys.readouterr().err
    assert not sweep.exists()


def test_sweep_file_expands_for_validation(capsys, tmp_path):
    code = main(["run", "-m", "+sweep=k2_scale", f"hydra.sweep.dir={tmp_path}/s", "sim.dt=-1"])
    assert code == 2 and "sim.dt" in capsys.readouterr().err


def test_batched_grid_gives_every_point_its_own_run_directory(tmp_path):
    job = tmp_path / "g"
    out = dpexp("run", *SHORT, "grid=k2_scale", f"hydra.run.dir={job}")
    assert out.returncode == 0, out.stderr
    table = pd.read_csv(job / "metrics.csv")
    assert len(table) == 20 and set(table["status"]) == {"ok"}
    with h5py.File(job / "7" / "run.h5") as f:
        assert "controller.K2_scale=2.0" in f.attrs["overrides"]
    single = tmp_path / "one"
    assert dpexp("run", *SHORT, "controller.K2_scale=2.0", f"hydra.run.dir={single}").returncode == 0
    with h5py.File(job / "7" / "run.h5") as a, h5py.File(single / "run.h5") as b:
        assert (a["eta"][()] == b["eta"][()]).all() and (a["tau"][()] == b["tau"][()]).all()


def test_same_seed_is_bit_identical_and_another_seed_differs(tmp_path):
    from dpexp import compose, simulate

    a = simulate(compose([*SHORT, "sim.seed=3"]))
    b = simulate(compose([*SHORT, "sim.seed=3"]))
    c = simulate(compose([*SHORT, "sim.seed=4"]))
    for name in a.signals:
        assert (a[name] == b[name]).all(), name
    assert not (a["eta_measured"] == c["eta_measured"]).all()
    assert not (a["waves/phase"] == c["waves/phase"]).all()


@pytest.mark.slow
def test_sigkill_and_rerun_give_the_same_table(tmp_path):
    """Kill a joblib sweep at several moments; the rerun's table equals an uninterrupted sweep's."""
    args = ["run", "-m", "+sweep=k2_scale", "sim.duration=200", "hydra/launcher=joblib",
            "hydra.launcher.n_jobs=2"]
    ref = tmp_path / "ref"
    assert dpexp(*args, f"hydra.sweep.dir={ref}").returncode == 0
    target = tmp_path / "killed"
    for delay in (6.0, 9.0, 12.0):
        proc = subprocess.Popen([sys.executable, "-m", "dpexp.cli", *args, f"hydra.sweep.dir={target}"],
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
        time.sleep(delay)
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    assert dpexp(*args, f"hydra.sweep.dir={target}").returncode == 0
    assert (target / "metrics.csv").read_text().replace(str(target), "") == \
        (ref / "metrics.csv").read_text().replace(str(ref), "")
    for path in target.glob("*/run.h5"):
        with h5py.File(path) as f:
            assert f.attrs["status"] in ("ok", "diverged")
    assert not list(target.rglob("*.tmp"))


@pytest.mark.slow
def test_submitit_local_runs_a_four_point_sweep(tmp_path):
    sweep = tmp_path / "sub"
    out = dpexp("run", "-m", *SHORT, "hydra/launcher=submitit_local", "hydra.launcher.timeout_min=10",
                f"hydra.sweep.dir={sweep}", "controller.K2_scale=0.5,1,1.5,2")
    assert out.returncode == 0, out.stderr
    table = pd.read_csv(sweep / "metrics.csv")
    assert len(table) == 4 and set(table["status"]) == {"ok"}


def test_a_swept_grid_gives_one_row_per_point_in_the_sweep_table(tmp_path):
    sweep = tmp_path / "s"
    out = dpexp("run", "-m", *SHORT, "grid=k2_scale", "controller=proposed,baseline",
                f"hydra.sweep.dir={sweep}")
    assert out.returncode == 0, out.stderr
    table = pd.read_csv(sweep / "metrics.csv")
    assert len(table) == 40 and list(table.columns[:4]) == ["job", "point", "run_dir", "status"]
    assert list(table["run_dir"][:2]) == ["0/0", "0/1"] and set(table["job"]) == {0, 1}
    before = (sweep / "metrics.csv").read_text()
    collect(sweep)
    assert (sweep / "metrics.csv").read_text() == before


def test_collect_refuses_a_directory_that_is_not_a_sweep(tmp_path):
    with pytest.raises(FileNotFoundError, match="not a sweep"):
        collect(tmp_path)


def test_the_multirun_progress_line_counts_the_table_rows_against_the_sweeps_total(tmp_path, monkeypatch):
    import os
    import time

    from dpexp.apps.app import sweep_progress

    (tmp_path / "metrics.csv").write_text("job,status\n0,ok\n1,diverged\n")
    (tmp_path / "multirun.yaml").write_text("{}\n")
    start = time.time() - 20.0
    os.utime(tmp_path / "multirun.yaml", (start, start))
    monkeypatch.setenv("DPEXP_SWEEP_TOTAL", "4")
    line = sweep_progress(tmp_path, now=start + 20.0)
    assert line.startswith("dpexp sweep:  50%") and "2/4 [00:20<00:20" in line
