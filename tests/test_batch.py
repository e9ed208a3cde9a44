"""Lockstep batches (dpexp.core.batch): every point of a batch equals its single run bit for bit, for every
law, observer, actuator stage, sensor chain and load; diverged points are masked; the units a stream of
problems is cut into; sim.batch as a config key."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from dpexp.apps.api import compose
from dpexp.apps.runner import prepare
from dpexp.config.checks import batch_size
from dpexp.config.validation import validate
from dpexp.core import batch, engine
from tests.conftest import assert_one_line_error
from tests.test_user_actuator import LAGGED as LAGGED_STAGE
from tests.test_user_actuator import YAML as STAGE_YAML
from tests.test_user_law import readme_blocks, write_files
from tests.test_user_load import LAG
from tests.test_user_sensor import LAGGED as LAGGED_SENSOR
from tests.test_user_sensor import YAML as SENSOR_YAML

# 210 s at the default 0.05 s step: 4200 steps, so every run crosses a block boundary (engine.BLOCK).
SHORT = ["sim.duration=210"]
# The points of a batch: other seeds (noise and wave draw), initial states and set-points.
POINTS = [[], ["sim.seed=7"], ["sim.eta0=[5,-10,30]", "sim.seed=7"], ["sim.eta_d=[2,1,5]"]]
BUILT_IN = {
    "proposed, the paper's loop": ["sea=state3", "sensors=paper"],
    "baseline": ["controller=baseline", "sea=state3", "sensors=paper"],
    "open loop, continuous": ["controller=open_loop", "sea=state2", "sensors=ideal"],
    "PID on the observer, thrusters": ["controller=pid", "observer=passive", "actuators=thrusters",
                                       "sea=state3", "sensors=paper"],
    "proposed on the observer": ["observer=passive", "controller.velocity=observer",
                                 "controller.position=observer", "sea=state3", "sensors=paper"],
}


def problems(base: list[str], points: list[list[str]] = POINTS) -> list:
    return [prepare(validate(compose([*base, *SHORT, *extra])))[1] for extra in points]


def assert_same(a: engine.Trajectory, b: engine.Trajectory) -> None:
    """Bit for bit (what the issue asks is 1e-12): every signal, the accumulators, the final state."""
    assert (a.status, a.steps) == (b.status, b.steps)
    assert set(a.signals) == set(b.signals)
    for name, data in a.signals.items():
        np.testing.assert_array_equal(data, b.signals[name], err_msg=name)
    np.testing.assert_array_equal(a.acc, b.acc)
    np.testing.assert_array_equal(a.x, b.x)


@pytest.mark.parametrize("case", list(BUILT_IN))
def test_a_batch_equals_its_single_runs(case):
    probs = problems(BUILT_IN[case])
    assert len({batch.batch_key(p) for p in probs}) == 1
    for got, want in zip(batch.integrate_batch(probs), [engine.integrate(p) for p in probs], strict=True):
        assert_same(got, want)
        assert got.status == "ok" and got.time[-1] == 210.0


def test_gains_of_the_proposed_law_in_one_batch():
    probs = problems(BUILT_IN["proposed, the paper's loop"],
                     [[f"controller.K1_scale={k1}", f"controller.K2_scale={k2}"] for k1 in (0.5, 2.0)
                      for k2 in (0.5, 1.0, 3.0)])
    got = batch.integrate_batch(probs)
    for g, p in zip(got, probs, strict=True):
        assert_same(g, engine.integrate(p))
    assert len({g.signals["eta"][-1, 0] for g in got}) == len(got)  # the gains matter


def test_a_diverging_point_is_masked_and_the_others_go_on():
    """Open loop with a 100 m divergence limit: the point pushed at 5 m/s leaves it after about 20 s; the
    batch stops integrating it (its steps are the single run's) and the others run to the end."""
    base = ["controller=open_loop", "sea=calm", "sim.max_position=100"]
    probs = problems(base, [[], ["sim.nu0=[5,0,0]"], ["sim.eta0=[0,0,0]"]])
    got = batch.integrate_batch(probs)
    for g, p in zip(got, probs, strict=True):
        assert_same(g, engine.integrate(p))
    assert [g.status for g in got] == ["ok", "diverged", "ok"]
    assert got[1].steps < 600 and got[0].steps == got[2].steps == 4200


def test_all_points_diverged_stops_the_batch():
    probs = problems(["controller=open_loop", "sea=calm", "sim.max_position=100"],
                     [["sim.nu0=[5,0,0]"], ["sim.nu0=[0,-6,0]"]])
    assert [g.status for g in batch.integrate_batch(probs)] == ["diverged", "diverged"]


def _user_folder(tmp_path: Path, monkeypatch) -> None:
    """The README's law and loads, the lag load and the lagged sensor of the other tests, in one folder."""
    for title in ("## Your own control law", "## Your own load"):
        write_files(tmp_path, readme_blocks(title)[0])
    (tmp_path / "lag.py").write_text(LAG)
    (tmp_path / "conf" / "loads" / "lag.yaml").write_text(
        "lag:\n  component: lag.py\n  K: [1.0e4, 2.0e4, 3.0e6]\n  T: 15.0\n")
    (tmp_path / "lagged_sensor.py").write_text(LAGGED_SENSOR)
    (tmp_path / "conf" / "sensors").mkdir(parents=True, exist_ok=True)
    (tmp_path / "conf" / "sensors" / "lagged.yaml").write_text(
        SENSOR_YAML.replace("lagged.py", "lagged_sensor.py"))
    (tmp_path / "lagged_stage.py").write_text(LAGGED_STAGE)
    (tmp_path / "conf" / "actuators").mkdir(parents=True, exist_ok=True)
    (tmp_path / "conf" / "actuators" / "lagged.yaml").write_text(STAGE_YAML.replace("lagged.py",
                                                                                     "lagged_stage.py"))
    monkeypatch.chdir(tmp_path)


@pytest.mark.slow
@pytest.mark.parametrize("case", ["law, loads, sensor", "actuator stage"])
def test_a_batch_of_user_components_equals_its_single_runs(tmp_path, monkeypatch, case):
    _user_folder(tmp_path, monkeypatch)
    base = {"law, loads, sensor": ["controller=pd", "+loads=[mooring,lag]", "sensors=lagged", "sea=state3"],
            "actuator stage": ["controller=pid", "observer=passive", "actuators=lagged", "sea=state3",
                               "sensors=paper"]}[case]
    probs = problems(base)
    for got, want in zip(batch.integrate_batch(probs), [engine.integrate(p) for p in probs], strict=True):
        assert_same(got, want)


def test_integrate_iter_keeps_the_order_across_structures_and_batch_sizes():
    """Problems of two durations interleaved, batches of 2 and off, on 2 threads: each trajectory is its
    single run's, in the order given."""
    probs = []
    for i, extra in enumerate(POINTS * 2):
        duration = "sim.duration=210" if i % 3 else "sim.duration=60"
        probs.append(prepare(validate(compose(["sea=state3", "sensors=paper", *extra, duration,
                                               f"sim.batch={'off' if i == 5 else 2}"])))[1])
    for got, p in zip(batch.integrate_iter(probs, workers=2), probs, strict=True):
        assert_same(got, engine.integrate(p))


def _fake(steps: int, size: int) -> SimpleNamespace:
    return SimpleNamespace(loop=SimpleNamespace(__name__="loop"), n_steps=steps, log_every=10, dt=0.05,
                           max_pos=1e4, max_vel=50.0, sensor=SimpleNamespace(continuous=False), batch=size)


@pytest.mark.parametrize("steps,size,workers,expected", [
    ([1] * 10, 4, 2, [4, 4, 1, 1]),  # full batches, then the rest split over the threads
    ([1] * 16, 16, 2, [8, 8]),  # a small grid still keeps both threads busy
    ([1] * 5, 0, 2, [1] * 5),  # off: each alone
    ([1, 1, 1, 2, 2, 1], 8, 1, [3, 2, 1]),  # a change of structure ends a batch
    ([1] * 7, 3, 4, [3, 3, 1]),
])
def test_batches_cut_a_stream_into_units(steps, size, workers, expected):
    probs = [_fake(s, size) for s in steps]
    units = list(batch.batches(iter(probs), workers))
    assert [len(u) for u in units] == expected
    assert [p for u in units for p in u] == probs  # in order, none lost
    assert all(len({batch.batch_key(p) for p in u}) == 1 for u in units)


def test_mixed_structures_are_refused_by_integrate_batch():
    probs = [prepare(validate(compose([f"sim.duration={d}"])))[1] for d in (20, 30)]
    with pytest.raises(ValueError, match="do not share one structure"):
        batch.integrate_batch(probs)


@pytest.mark.parametrize("value", ["0", "4097", "-3", "2.5", "true", "fast", "[4]", "AUTO"])
def test_bad_batch_sizes_are_one_line_errors(value):
    pattern = r"^sim\.batch: .* is not allowed; allowed: auto, off, or a whole number of points from 1 to 40"
    assert_one_line_error([f"sim.batch={value}"], pattern)


def test_batch_size_of_the_config():
    """auto: 16 points, fewer where their logs would pass 32 MiB (a 1000 s run of the proposed law logs
    about 1.6 MB; 20,000 s about 33 MB, so each runs alone), the budget counting the same."""
    from dpexp.config import budget

    for duration, points in ((10, 16), (1000, 16), (4000, 5), (20000, 1)):
        cfg = validate(compose([f"sim.duration={duration}"]))
        prob = prepare(cfg)[1]
        assert prob.batch == points == batch_size("auto", budget.log_bytes(cfg)[1]), duration
        columns = prob.log_size + prob.law.x0.size + 1
        assert budget.log_bytes(cfg)[1] == 8.0 * (prob.n_steps // prob.log_every + 1) * columns
    assert prepare(validate(compose(["sim.duration=10", "sim.batch=off"])))[1].batch == 0
    assert prepare(validate(compose(["sim.duration=10", "sim.batch=64"])))[1].batch == 64


def test_a_grid_made_without_batches_is_resumed_with_them(tmp_path):
    """sim.batch changes how a grid is integrated, not its runs: a rerun with batches reuses every run."""
    import pandas as pd

    from tests.test_sweep import SHORT as SWEEP_SHORT
    from tests.test_sweep import dpexp

    job = tmp_path / "g"
    first = dpexp("run", *SWEEP_SHORT, "grid=k2_scale", f"hydra.run.dir={job}", "sim.batch=off")
    assert first.returncode == 0, first.stderr
    mtimes = {p: p.stat().st_mtime_ns for p in job.glob("*/run.h5")}
    table = pd.read_csv(job / "metrics.csv")
    again = dpexp("run", *SWEEP_SHORT, "grid=k2_scale", f"hydra.run.dir={job}", "sim.batch=4")
    assert again.returncode == 0, again.stderr
    assert len(mtimes) == 20 and {p: p.stat().st_mtime_ns for p in job.glob("*/run.h5")} == mtimes
    again_table = pd.read_csv(job / "metrics.csv")  # its override columns name this job's sim.batch
    assert list(again_table["sim.batch"]) == [4] * 20
    assert again_table.drop(columns="sim.batch").equals(table.drop(columns="sim.batch"))


def test_a_multirun_resumes_whatever_its_batch_and_progress_settings(tmp_path):
    """Neither a sweep's directory name nor its check of the jobs already there counts sim.batch or
    sim.progress: the rerun of a sweep with other settings resumes it."""
    from dpexp.apps.sweepdir import fixed_tag
    from tests.test_sweep import SHORT as SWEEP_SHORT
    from tests.test_sweep import dpexp

    assert fixed_tag(["sim.batch=off", "sim.progress=on", "controller=baseline"]) == "@controller=baseline"
    args = ["run", "-m", *SWEEP_SHORT, "sim.seed=0,1", f"hydra.sweep.dir={tmp_path / 's'}"]
    first = dpexp(*args, "sim.batch=off", "sim.progress=off")
    assert first.returncode == 0, first.stderr
    again = dpexp(*args)
    assert again.returncode == 0 and again.stdout.count("(reused)") == 2, again.stderr


def test_same_experiment_sets_aside_only_the_execution_keys():
    from dpexp.io.store import config_text, same_experiment

    def text(*extra):
        return config_text(compose(["sim.duration=10", *extra]))

    assert same_experiment(text(), text("sim.batch=off"))
    assert same_experiment(text("sim.progress=off"), text("sim.batch=3"))
    assert "  batch: auto\n" in text()
    assert same_experiment(text().replace("  batch: auto\n", ""), text())  # a run made before the key
    assert not same_experiment(text(), text("sim.seed=1"))
    assert not same_experiment(text(), text("sim.batch=off", "sim.seed=1"))
    assert not same_experiment(text(), "{not yaml")
