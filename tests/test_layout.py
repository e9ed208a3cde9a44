"""The declared layouts (dpexp.numerics.layout): no gap or overlap, the packers' sizes and contents by name,
every log column written by the compiled logger and the numpy reference, and every logged signal named with
units."""

from __future__ import annotations

import numpy as np
import pytest

from dpexp import compose
from dpexp.apps.runner import UNITS, _signals, prepare, wave_field
from dpexp.config.validation import validate
from dpexp.control import kernels
from dpexp.core import engine as eng
from dpexp.core import loop
from dpexp.core.problem import build_problem, controller_vector, memory_arrays, plant_vector
from dpexp.numerics.layout import (
    CONTROL,
    LAYOUTS,
    LOG,
    MEMORY_PAIR,
    PLANT,
    STATE,
    THETA_ROWS,
    WAVE_ROWS,
    WAVE_TABLE,
    WORK,
    Layout,
    state_tail,
)
from dpexp.physics import kernels_waves
from tests.conftest import MSS_DIR

ALL_ON = ["sea=state3", "sensors=paper", "ship.crossflow=true", "sim.duration=2", "sim.log_dt=0.5"]


@pytest.mark.parametrize("name", list(LAYOUTS))
@pytest.mark.parametrize("n", [0, 1, 7])
def test_each_layout_tiles_its_vector_without_gap_or_overlap(name, n):
    lay = LAYOUTS[name]
    tail = {t: n + i for i, t in enumerate(lay.tail)}
    covered = np.zeros(lay.size(**tail), int)
    for field, off, size in lay.fields(**tail):
        covered[off:off + size] += 1
        assert lay.slice(field, **tail) == slice(off, off + size)
    assert np.all(covered == 1), (name, covered)
    assert len(set(lay.names)) == len(lay.names)
    offsets = [off for _, off, _ in lay.fields(**tail)]
    assert offsets == sorted(offsets) and offsets[0] == 0


def test_kernel_constants_are_plain_ints_taken_from_the_layouts():
    """numba freezes module-level ints as compile-time constants; a few spot checks of the derivation."""
    for module in (kernels, kernels_waves, loop):
        for key, value in vars(module).items():
            if key[:2] in ("P_", "W_", "C_", "R_", "X_", "L_", "A_", "H_", "M_", "O_", "T_", "Z_") \
                    or key.startswith(("WS_", "SC_")):
                assert type(value) is int, (module.__name__, key)
    assert PLANT.offset("D") == kernels.P_D and CONTROL.offset("rbf_K") == kernels.R_K
    assert LOG.offset("controller/delta_hat") == loop.L_DELTA and STATE.offset("theta") == loop.X_THETA
    assert WAVE_ROWS.offset("drift_slope") == kernels_waves.WS_MDS
    # every log column has its constant in the logger
    logged = {v for k, v in vars(loop).items() if k.startswith("L_")}
    assert logged == {off for _, off, _ in LOG.fields()}


def test_tail_fields_need_their_sizes_and_packing_checks_sizes():
    assert STATE.offset("theta") == STATE.fixed  # the first tail field: a compile-time offset
    with pytest.raises(TypeError, match="theta"):
        STATE.offset("memory")
    assert STATE.offset("memory", theta=6) == STATE.fixed + 6
    assert STATE.size(**state_tail(4, 5)) == STATE.fixed + THETA_ROWS * 4 + 5
    with pytest.raises(ValueError, match="'nu' holds 3 values, got 2"):
        STATE.pack({"nu": [1.0, 2.0]}, theta=0, memory=0)
    with pytest.raises(ValueError, match="fields not given"):
        PLANT.pack({"D": np.zeros(9)}, complete=True)
    with pytest.raises(KeyError):
        PLANT.offset("Dmat")
    with pytest.raises(ValueError, match="duplicate"):
        Layout(("a", 1), ("a", 2))
    with pytest.raises(ValueError, match="positive"):
        Layout(("a", 0))
    x = STATE.pack({"eta": [1, 2, 3], "memory": [7, 8]}, theta=3, memory=2)
    parts = STATE.unpack(x, theta=3)  # the last unknown tail size is inferred
    assert list(parts["memory"]) == [7, 8] and list(parts["eta"]) == [1, 2, 3] and parts["theta"].size == 3


@pytest.mark.parametrize("law", ["proposed", "baseline", "open_loop"])
def test_packers_produce_the_declared_sizes_and_named_contents(law):
    cfg = validate(compose([*ALL_ON, f"controller={law}"]))
    field, model = wave_field(cfg)
    prob = build_problem(cfg, field, model)
    n_l = prob.widths.shape[0]
    pp = plant_vector(cfg)
    assert pp.shape == (PLANT.size(),)
    np.testing.assert_allclose(PLANT.get(pp, "Minv").reshape(3, 3) @ np.array(cfg.ship.M), np.eye(3),
                               atol=1e-12)
    assert PLANT.get(pp, "Lpp")[0] == cfg.ship.Lpp and PLANT.get(pp, "crossflow")[0] == 1.0
    ctl, _, _ = controller_vector(cfg.controller)
    assert ctl.shape == (CONTROL.size(rbf_K=n_l),) and CONTROL.get(ctl, "law")[0] == kernels.__dict__[
        {"proposed": "LAW_PROPOSED", "baseline": "LAW_BASELINE", "open_loop": "LAW_OPEN"}[law]]
    if law == "open_loop":
        np.testing.assert_array_equal(CONTROL.get(ctl, "tau"), cfg.controller.tau)
    else:
        np.testing.assert_array_equal(CONTROL.get(ctl, "K2"), cfg.controller.K2)
        assert CONTROL.get(ctl, "rbf_K", rbf_K=n_l).shape == (n_l,)
    x0 = STATE.unpack(prob.x0, **state_tail(n_l, 0))
    np.testing.assert_allclose(x0["eta"], np.array(cfg.sim.eta0) * [1, 1, np.pi / 180])
    np.testing.assert_allclose(x0["b"], np.array(cfg.sea.bias.b0) * 1e3)
    assert x0["delta_hat"][0] == (cfg.controller.delta_hat0 if law == "proposed" else 0.0)
    assert prob.plant.w_tab.shape[2] == WAVE_TABLE.size()
    work, wstate, wphase = eng.workspace(prob)
    assert work.shape[0] == WORK.size() and wstate.shape[0] == WAVE_ROWS.size()


def test_memory_index_and_state_sizes_with_fluid_memory():
    if not (MSS_DIR / "supply.mat").is_file():
        pytest.skip(f"MSS vessel files not found in {MSS_DIR}")
    from dpexp.apps.runner import hydro_db

    cfg = validate(compose([f"ship.hydro_file={MSS_DIR / 'supply.mat'}", "ship.fluid_memory=true",
                            "ship.matrices=memory", "sim.duration=1"]))
    memory = hydro_db(cfg.ship.hydro_file).fluid_memory
    idx, A, B, _ = memory_arrays(memory)
    assert idx.shape[1] == MEMORY_PAIR.size()
    orders, offsets = idx[:, MEMORY_PAIR.offset("order")], idx[:, MEMORY_PAIR.offset("offset")]
    assert list(offsets) == list(np.cumsum(orders) - orders) and orders.sum() == B.size
    assert A.size == (orders**2).sum()
    _, prob = prepare(cfg)
    assert prob.x0.size == STATE.size(**state_tail(prob.widths.size, B.size))


def test_every_log_column_is_written_and_every_logged_signal_has_a_name_and_units():
    """The log starts as NaN: after a short run with every part modelled, no column may be left NaN, in
    the engine or in the numpy reference; every field of LOG and every signal of a run has units."""
    from dpexp.core.reference import integrate_reference

    cfg, prob = prepare(validate(compose(ALL_ON)))
    traj = eng.integrate(prob)
    ref = integrate_reference(cfg, prob.waves)
    for t in (traj, ref):
        assert t.log.shape == (5, LOG.size()) and not np.isnan(t.log).any()
        assert not np.isnan(t.theta).any()
    np.testing.assert_allclose(traj.log, ref.log, rtol=1e-9, atol=1e-9 * np.abs(ref.log).max())
    for name in LOG.names:
        assert isinstance(UNITS.get(name), str) and UNITS[name], name
    signals = _signals(cfg, prob, traj)
    assert set(LOG.names) <= set(signals)  # all parts modelled: every column is a signal
    for name, data in signals.items():
        assert isinstance(UNITS.get(name), str) and UNITS[name], name
        if name in LOG.names:
            np.testing.assert_array_equal(data.reshape(len(traj.log), -1), traj.log[:, LOG.slice(name)])


def test_delta_hat_is_in_newtons():
    """h_r = -z2 delta_hat^2 / (delta_hat ||z2|| + rho) is a force (eq. 24): delta_hat is in N."""
    from dpexp.core.metrics import UNITS as METRIC_UNITS

    assert UNITS["controller/delta_hat"] == "N" and METRIC_UNITS["delta_hat_final"] == "N"
