"""The compiled engine against the plain numpy reference loop (dpexp.core.reference) on 100 s runs.

Agreement is norm-wise per logged signal column: ||engine - reference|| / ||reference|| <= 1e-9 (a column
that is identically zero in the reference must be zero in the engine to 1e-9 of the run's scale).
"""

from __future__ import annotations

import numpy as np
import pytest

from dpexp import compose
from dpexp.apps.runner import wave_field
from dpexp.config.validation import validate
from dpexp.core import batch
from dpexp.core import engine as eng
from dpexp.core.problem import build_problem
from dpexp.core.reference import integrate_reference
from tests.conftest import MSS_DIR

MSS = MSS_DIR
FULL = ["ship=supply", "sea=state3", "sensors=paper", "sim.duration=100"]


def both(overrides: list[str]):
    cfg = validate(compose(overrides))
    field, model = wave_field(cfg)
    return eng.integrate(build_problem(cfg, field, model)), integrate_reference(cfg, field)


def assert_agree(a: eng.Trajectory, b: eng.Trajectory, rtol: float = 1e-9) -> None:
    assert a.status == b.status and a.steps == b.steps
    np.testing.assert_array_equal(a.time, b.time)
    assert list(a.signals) == list(b.signals)
    sa, sb = _columns(a), _columns(b)
    assert sa.shape == sb.shape
    ref = np.linalg.norm(sb, axis=0)
    err = np.linalg.norm(sa - sb, axis=0)
    floor = rtol * np.abs(sb).max()
    bad = err > rtol * ref + np.where(ref == 0.0, floor, 0.0)
    assert not bad.any(), f"columns {np.flatnonzero(bad)}: rel. errors {(err / np.maximum(ref, 1e-300))[bad]}"
    np.testing.assert_allclose(a.acc, b.acc, rtol=rtol, atol=rtol * np.abs(b.acc).max())
    np.testing.assert_allclose(a.x, b.x, rtol=rtol, atol=rtol * np.abs(b.x).max())


def _columns(t: eng.Trajectory) -> np.ndarray:
    """Every named signal of a trajectory as columns (time first)."""
    return np.concatenate([d.reshape(len(t.time), -1) for d in t.signals.values()], axis=1)


CASES = {"proposed": [], "baseline": ["controller=baseline"], "newman": ["sea.waves.newman=true"],
         "crossflow": ["ship.crossflow=true"]}


@pytest.mark.parametrize("extra", list(CASES.values()), ids=list(CASES))
def test_engine_agrees_with_numpy_reference(extra):
    assert_agree(*both([*FULL, *extra]))


def test_engine_agrees_with_numpy_reference_on_mss_tables():
    if not (MSS / "supply.mat").is_file():
        pytest.skip(f"MSS vessel files not found in {MSS}")
    assert_agree(*both([*FULL, f"ship.hydro_file={MSS / 'supply.mat'}"]))


def test_engine_agrees_with_numpy_reference_on_a_diverging_run():
    a, b = both(["ship=supply76", "sea=calm", "sensors=ideal", "controller=open_loop",
                 "controller.tau=[1e7,0,0]", "sim.max_velocity=0.3", "sim.duration=100"])
    assert a.status == "diverged"
    assert_agree(a, b)


def test_integrate_many_is_bit_identical_to_integrate():
    cfgs = [validate(compose([*FULL, "sim.duration=30", f"sim.seed={s}"])) for s in range(3)]
    probs = []
    for cfg in cfgs:
        field, model = wave_field(cfg)
        probs.append(build_problem(cfg, field, model))
    many = batch.integrate_many(probs, workers=2)
    for p, m in zip(probs, many, strict=True):
        one = eng.integrate(p)
        np.testing.assert_array_equal(_columns(one), _columns(m))
        np.testing.assert_array_equal(one.acc, m.acc)


@pytest.mark.parametrize("matrices", ["memory", "dp_block"])
def test_engine_agrees_with_numpy_reference_with_fluid_memory(matrices):
    """The fluid-memory states (supply's *ABC.mat fit) in both implementations."""
    if not (MSS / "supply.mat").is_file():
        pytest.skip(f"MSS vessel files not found in {MSS}")
    from dpexp.apps.runner import prepare

    cfg = validate(compose([*FULL, f"ship.hydro_file={MSS / 'supply.mat'}", "ship.fluid_memory=true",
                            f"ship.matrices={matrices}"]))
    eff, prob = prepare(cfg)
    memory = prob.builtin.tails[prob.builtin.names.index("memory")]  # the fluid-memory load's tail sizes
    assert memory["STATE"]["states"] == 19  # 4 + 4 + 4 + 4 + 3 states (surge, sway, sway-yaw, yaw-sway, yaw)
    ref = integrate_reference(eff, prob.waves, _memory(cfg))
    assert_agree(eng.integrate(prob), ref)


def _memory(cfg):
    from dpexp.physics.hydro import load_mss

    return load_mss(cfg.ship.hydro_file).fluid_memory
