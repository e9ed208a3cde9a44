"""``dpexp tune``: bad search spaces refused before anything runs, a study resumed and extended in its
SQLite file, a best.yaml that ``dpexp run`` accepts, failed and diverged runs as failed and pruned trials,
a multi-objective study's Pareto set, a SIGKILL mid-study, and ``dpexp run objective=...``'s float."""

from __future__ import annotations

import json
import math
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import optuna
import pytest
from optuna.trial import TrialState

from dpexp.apps.tune_objective import Constraint, Objective, evaluate
from dpexp.cli import main

ROOT = Path(__file__).resolve().parents[1]
FAST = ["sim.duration=20", "tune.objectives=[{metric:iae_north}]"]  # finite whatever the gains


def _study(out: Path, name: str = "example1_settling") -> optuna.Study:
    return optuna.load_study(study_name=name, storage=f"sqlite:///{out / 'study.db'}")


def _states(study: optuna.Study) -> dict[str, int]:
    trials = study.get_trials(deepcopy=False)
    states = [t.state.name for t in trials]
    return {s: states.count(s) for s in dict.fromkeys(states)}


K1 = "tune.params.controller.K1_scale"


@pytest.mark.parametrize(("args", "field"), [
    ([f"{K1}.low=2", f"{K1}.high=1"], f"{K1}.low"),
    ([f"{K1}.low=1", f"{K1}.high=1"], f"{K1}.low"),
    (["+tune.params.controller.nope={low:1,high:2}"], "tune.params.controller.nope"),
    (["+tune.params.ship.name={low:1,high:2}"], "tune.params.ship.name"),
    (["+tune.params.controller.K1={low:1,high:2}"], "tune.params.controller.K1"),
    ([f"{K1}.low=0"], f"{K1}.low"),  # with log: true
    ([f"{K1}.low=0", f"{K1}.log=false"], K1),  # K1_scale = 0 is refused by the config
    ([f"+{K1}.spread=3"], f"{K1}.spread"),
    (["+tune.params.controller.nodes={low:4,high:8,type:float}"], "tune.params.controller.nodes.type"),
    (["+tune.params.controller.Gamma_scale={choices:[]}"], "tune.params.controller.Gamma_scale.choices"),
    (["tune.objectives=[{metric:speed}]"], "tune.objectives[0].metric"),
    (["tune.objectives=[{metric:iae_north+nope}]"], "tune.objectives[0].metric"),
    (["tune.objectives=[{metric:iae_north,direction:up}]"], "tune.objectives[0].direction"),
    (["tune.objectives=[]"], "tune.objectives"),
    (["tune.constraints=[{metric:settling_time}]"], "tune.constraints[0]"),
    (["tune.n_trials=0"], "tune.n_trials"),
    (["tune.sampler=cmaes"], "tune.sampler"),
    (["tune.seeds=0"], "tune.seeds"),
    (["tune=nope"], "tune"),
    (["tune.storage=foo://x"], "tune.storage"),
    (["grid=k2_scale"], "grid"),
    (["-m"], "-m"),
])
def test_bad_input_is_one_line_exit_2_and_no_files(tmp_path, capsys, args, field):
    out = tmp_path / "study"
    code = main(["tune", f"tune.out={out}", *args])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1 and field in err and "allowed" in err, err
    assert not any(tmp_path.iterdir())


def test_an_unknown_objective_metric_in_dpexp_run_is_refused(tmp_path, capsys):
    assert main(["run", "objective=speed", f"hydra.run.dir={tmp_path / 'r'}"]) == 2
    err = capsys.readouterr().err
    assert "objective: 'speed' is not a metric; allowed: settling_time" in err
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize("name", [p.stem for p in sorted((ROOT / "dpexp" / "conf" / "tune").glob("*.yaml"))])
def test_every_tune_option_composes_and_its_space_checks(name):
    from dpexp.apps.tune_main import setup_of

    setup, tune, choices = setup_of([f"tune={name}"])
    assert setup.space and setup.objectives and tune.study and choices["controller"] == "proposed"
    assert all(p.key.startswith("controller.") and p.low < p.high for p in setup.space)


@pytest.mark.slow
def test_a_rerun_with_more_trials_extends_the_study_and_best_yaml_runs(tmp_path, capsys):
    out = tmp_path / "study"
    args = ["tune", f"tune.out={out}", "tune.batch=4", *FAST]
    assert main([*args, "tune.n_trials=8"]) == 0
    first = {t.number: t.params for t in _study(out).trials}
    assert main([*args, "tune.n_trials=12"]) == 0
    study = _study(out)
    assert _states(study) == {"COMPLETE": 12}
    assert {t.number: t.params for t in study.trials[:8]} == first  # the first 8 kept, 4 added
    assert len({tuple(t.params.values()) for t in study.trials}) == 12
    for t in study.trials:
        assert (out / t.user_attrs["run_dirs"][0] / "run.h5").is_file()
        assert json.loads((out / t.user_attrs["run_dirs"][0] / "metrics.json").read_text())["status"] == "ok"
    rows = (out / "trials.csv").read_text().splitlines()
    assert len(rows) == 13 and "params_controller.K1_scale" in rows[0] and "iae_north" in rows[0]
    assert all((out / f"{s}.{e}").is_file() for s in ("history", "importance") for e in ("png", "pdf"))
    best = study.best_trial
    assert best.values[0] == min(t.values[0] for t in study.trials)
    # best.yaml is an experiment file: copied into ./conf/experiment, dpexp run takes it
    work = tmp_path / "work"
    (work / "conf" / "experiment").mkdir(parents=True)
    shutil.copy(out / "best.yaml", work / "conf" / "experiment" / "tuned.yaml")
    run = subprocess.run([sys.executable, "-m", "dpexp.cli", "run", "experiment=tuned", "hydra.run.dir=r"],
                         cwd=work, capture_output=True, text=True, timeout=300,
                         env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert run.returncode == 0, run.stderr
    again = json.loads((work / "r" / "metrics.json").read_text())["metrics"]
    assert math.isclose(again["iae_north"], best.values[0], rel_tol=1e-12)


def test_failed_and_diverged_runs_are_failed_and_pruned_trials(tmp_path, monkeypatch, capsys):
    import dpexp.apps.batch as batch

    out = tmp_path / "study"
    args = ["tune", f"tune.out={out}", "tune.n_trials=4", "tune.batch=4", *FAST, "sim.duration=50"]
    space = ["+tune.params.sim.max_velocity={low:1e-5,high:2e-5}"]
    assert main([*args, *space]) == 0  # every run diverges at once (|nu| beyond sim.max_velocity)
    study = _study(out)
    assert _states(study) == {"PRUNED": 4}
    assert all(t.user_attrs["statuses"] == ["diverged"] for t in study.trials)
    assert not (out / "best.yaml").exists()

    def broken(*a, **k):
        raise RuntimeError("disk on fire")

    monkeypatch.setattr(batch, "finish", broken)
    assert main([*args, "tune.n_trials=6"]) == 2  # a stored study keeps its definition
    assert "was made with another tune.params" in capsys.readouterr().err
    assert main([*args, "tune.n_trials=6", *space, "sim.duration=60"]) == 2
    assert "was made with another config for its runs" in capsys.readouterr().err
    assert main([*args, "tune.study=broken"]) == 0
    study = _study(out, "broken")
    assert _states(study) == {"FAIL": 4}
    assert all(t.user_attrs["statuses"] == ["failed"] for t in study.trials)
    assert "FAIL" in (out / "trials.csv").read_text()


def test_a_multi_objective_study_writes_its_pareto_set(tmp_path):
    out = tmp_path / "study"
    assert main(["tune", "tune=deviation_energy", f"tune.out={out}", "tune.n_trials=8", "tune.batch=8",
                 "sim.duration=30", "tune.constraints=[]", "tune.seeds=2", "sim.seed=5"]) == 0
    study = _study(out, "deviation_energy")
    front = study.best_trials
    assert front and _states(study) == {"COMPLETE": 8}
    for t in study.trials:  # two seeds per trial, their mean metrics
        assert t.user_attrs["run_dirs"] == [f"trials/{t.number}/seed_5", f"trials/{t.number}/seed_6"]
        runs = [json.loads((out / d / "metrics.json").read_text()) for d in t.user_attrs["run_dirs"]]
        assert [[o for o in r["overrides"] if o.startswith("sim.seed=")] for r in runs] == [["sim.seed=5"],
                                                                                         ["sim.seed=6"]]
        runs = [r["metrics"] for r in runs]
        mean = sum(r["mean_abs_north"] + r["mean_abs_east"] for r in runs) / 2
        assert math.isclose(t.values[0], mean, rel_tol=1e-12)
    pareto = (out / "pareto.csv").read_text().splitlines()
    assert len(pareto) == len(front) + 1
    names = sorted(f"trial_{t.number}.yaml" for t in front)
    assert sorted(p.name for p in (out / "pareto").iterdir()) == names
    assert (out / "pareto.png").is_file() and not (out / "best.yaml").exists()
    for t in front:  # no trial of the front is dominated by another
        assert not any(all(a <= b for a, b in zip(o.values, t.values, strict=True)) and o.values != t.values
                       for o in study.trials)


def test_an_infeasible_or_unsettled_trial_is_not_the_best():
    obj, con = [Objective(("settling_time",))], [Constraint(("settling_time",), high=100.0)]
    assert evaluate(obj, con, [("ok", {"settling_time": 120.0})]).violations == [20.0]
    assert evaluate(obj, [], [("ok", {"settling_time": math.nan})]).state == "pruned"
    two = evaluate(obj, con, [("ok", {"settling_time": 80.0}), ("ok", {"settling_time": 100.0})])
    assert two.state == "complete" and two.values == [90.0] and two.violations == [-10.0]
    assert evaluate(obj, con, [("ok", {"settling_time": 80.0}), ("failed", {})]).state == "fail"
    assert evaluate([Objective(("settling_time",), target=90.0)], [],
                    [("ok", {"settling_time": 85.0})]).values == [5.0]


def test_a_hydra_sweeper_plugin_optimises_the_float_dpexp_run_objective_returns(tmp_path):
    """A sweeper plugin (tests/plugins: one job per value, the smallest return value kept) sees one float
    per job; dpexp validates the fixed overrides and leaves the jobs to the plugin."""
    found = tmp_path / "best_of.json"
    cmd = [sys.executable, "-m", "dpexp.cli", "run", "-m", "objective=mean_abs_north+mean_abs_east",
           "sim.duration=60", "hydra/sweeper=best_of", "hydra.sweeper.values=[0.5,3.0]",
           f"hydra.sweeper.out={found}", f"hydra.sweep.dir={tmp_path / 'sweep'}"]
    env = {**os.environ, "PYTHONPATH": f"{ROOT}{os.pathsep}{ROOT / 'tests' / 'plugins'}"}
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=300, env=env)
    assert out.returncode == 0, out.stderr
    got = json.loads(found.read_text())
    metrics = [json.loads((tmp_path / "sweep" / str(j) / "metrics.json").read_text())["metrics"]
               for j in (0, 1)]
    assert got["types"] == ["float", "float"]
    assert [float(r) for r in got["returns"]] == [m["mean_abs_north"] + m["mean_abs_east"] for m in metrics]
    assert got["best"] == 3.0  # the stiffer K1 brings the ship in sooner: a smaller mean deviation
    bad = subprocess.run([*cmd[:5], "objective=speed", *cmd[6:]], capture_output=True, text=True, timeout=300,
                         env=env)
    assert bad.returncode == 2 and "objective: 'speed' is not a metric" in bad.stderr


def _counts(db: Path) -> tuple[int, int]:
    """(complete trials, running trials that have their parameters: being evaluated) in the file."""
    import sqlite3

    try:
        with sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=1) as con:
            complete = con.execute("select count(*) from trials where state = 'COMPLETE'").fetchone()[0]
            running = con.execute("select count(distinct t.trial_id) from trials t join trial_params p on "
                                  "p.trial_id = t.trial_id where t.state = 'RUNNING'").fetchone()[0]
    except sqlite3.Error:
        return 0, 0
    return complete, running


@pytest.mark.slow
def test_sigkill_mid_study_then_a_rerun_completes_it_without_duplicates(tmp_path):
    out = tmp_path / "study"
    cmd = [sys.executable, "-m", "dpexp.cli", "tune", f"tune.out={out}", "tune.n_trials=16", "tune.batch=4",
           "sim.duration=500", "tune.objectives=[{metric:iae_north}]"]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline and proc.poll() is None:
        complete, running = _counts(out / "study.db")
        if complete >= 4 and running >= 1:
            break
        time.sleep(0.02)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    before = _states(_study(out))
    assert before.get("RUNNING", 0) >= 1 and before["COMPLETE"] < 16, before
    rerun = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=300)
    assert rerun.returncode == 0, rerun.stderr
    study = _study(out)
    trials = study.get_trials(deepcopy=False)
    lost = [t for t in trials if t.state == TrialState.FAIL]
    assert _states(study) == {"COMPLETE": 16, **({"FAIL": len(lost)} if lost else {})}
    assert len(lost) == before["RUNNING"] and all(t.user_attrs["interrupted"] for t in lost)
    retries = {t.user_attrs["retry_of"]: t for t in trials if "retry_of" in t.user_attrs}
    assert sorted(retries) == sorted(t.number for t in lost)  # each lost trial asked again, once
    # its parameters again (those it had: one killed while being asked has fewer, the sampler adds the rest)
    assert all(t.params.items() <= retries[t.number].params.items() for t in lost)
    assert len({tuple(t.params.values()) for t in trials if t.state == TrialState.COMPLETE}) == 16
