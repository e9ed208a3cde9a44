"""Sweep directories never mix experiments: fixed overrides in the name, conflicts refused, exact tables."""

import json

import pandas as pd

from dpexp.apps.sweepdir import fixed_tag
from dpexp.cli import main
from tests.test_sweep import SHORT, dpexp


def _mtimes(directory):
    return {p: p.stat().st_mtime_ns for p in directory.rglob("run.h5")}


def test_fixed_tag_is_readable_safe_and_bounded():
    assert fixed_tag([]) == ""
    assert fixed_tag(["hydra/launcher=joblib", "+sweep=k2", "paths.runs=/x", "sim.progress=off"]) == ""
    assert fixed_tag(["sea=state3", "controller=baseline"]) == "@controller=baseline,sea=state3"
    assert "/" not in fixed_tag(["ship.hydro_file=/a/b c.mat"])
    long = fixed_tag([f"controller.K1=[{i},{i},{i}]" for i in range(40)])
    assert len(long) < 110 and long != fixed_tag([f"controller.K1=[{i},{i},{i}]" for i in range(41)])


def test_a_sweep_file_rerun_with_other_fixed_overrides_keeps_every_result(tmp_path):
    runs = tmp_path / "runs"
    base = ["run", "-m", "+sweep=seeds", "sim.seed=0,1", *SHORT, f"paths.runs={runs}"]
    assert dpexp(*base).returncode == 0
    first = _mtimes(runs)
    out = dpexp(*base, "controller=baseline")
    assert out.returncode == 0, out.stderr
    dirs = sorted(p.name for p in (runs / "sweeps").iterdir())
    tag = "sim.duration=20,sim.log_dt=1"
    assert dirs == [f"seeds@controller=baseline,{tag}", f"seeds@{tag}"]
    assert all(first[p] == p.stat().st_mtime_ns for p in first)  # nothing replaced
    for d in (runs / "sweeps").iterdir():
        table = pd.read_csv(d / "metrics.csv")
        jobs = json.loads((d / "sweep.json").read_text())["jobs"]
        assert len(table) == len(jobs) == 2 and set(table["status"]) == {"ok"}
    assert set(pd.read_csv(runs / "sweeps" / dirs[0] / "metrics.csv")["controller"]) == {"baseline"}


def test_a_rerun_with_other_swept_values_is_refused_and_changes_nothing(tmp_path, capsys):
    sweep = tmp_path / "s"
    assert dpexp("run", "-m", *SHORT, f"hydra.sweep.dir={sweep}", "sim.seed=0,1").returncode == 0
    before, table = _mtimes(sweep), (sweep / "metrics.csv").read_text()
    code = main(["run", "-m", *SHORT, f"hydra.sweep.dir={sweep}", "sim.seed=1,0"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1
    assert "hydra.sweep.dir" in err and "job 0" in err and "sim.seed: 0 there, 1 now" in err
    assert _mtimes(sweep) == before and (sweep / "metrics.csv").read_text() == table


def test_a_shrunk_sweep_lists_exactly_its_jobs(tmp_path):
    sweep = tmp_path / "s"
    assert dpexp("run", "-m", *SHORT, f"hydra.sweep.dir={sweep}", "sim.seed=0,1,2").returncode == 0
    out = dpexp("run", "-m", *SHORT, f"hydra.sweep.dir={sweep}", "sim.seed=0,1")
    assert out.returncode == 0 and out.stdout.count("(reused)") == 2
    table = pd.read_csv(sweep / "metrics.csv")
    assert list(table["job"]) == [0, 1] and list(table["sim.seed"]) == [0, 1]
    assert (sweep / "2" / "run.h5").is_file()  # the dropped job's run stays on disk
    grown = dpexp("run", "-m", *SHORT, f"hydra.sweep.dir={sweep}", "sim.seed=0,1,2")
    assert grown.returncode == 0 and grown.stdout.count("(reused)") == 3
    assert len(pd.read_csv(sweep / "metrics.csv")) == 3


def test_a_run_directory_holding_another_config_is_never_replaced(tmp_path):
    run = tmp_path / "r"
    assert dpexp("run", *SHORT, f"hydra.run.dir={run}").returncode == 0
    before, record = _mtimes(run), (run / "metrics.json").read_text()
    out = dpexp("run", *SHORT, f"hydra.run.dir={run}", "sim.seed=7")
    assert out.returncode == 2 and len(out.stderr.strip().splitlines()) == 1
    assert "holds a finished run of another config (sim.seed: 0 there, 7 now)" in out.stderr
    assert _mtimes(run) == before and (run / "metrics.json").read_text() == record
    grid = tmp_path / "g"
    assert dpexp("run", *SHORT, "grid=k2_scale", f"hydra.run.dir={grid}").returncode == 0
    before = _mtimes(grid)
    out = dpexp("run", *SHORT, "grid=k2_scale", f"hydra.run.dir={grid}", "controller=baseline")
    assert out.returncode == 2 and "holds a finished run of another config" in out.stderr
    assert _mtimes(grid) == before
