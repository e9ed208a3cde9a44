"""The declared layouts (dpexp.numerics.layout): no gap or overlap, the packers' sizes and contents by name,
every log column written by the compiled logger and the numpy reference, and every logged signal named with
units."""

from __future__ import annotations

import numpy as np
import pytest

from dpexp import compose
from dpexp.apps.runner import prepare, signals, wave_field
from dpexp.config.validation import validate
from dpexp.control import nn, open_loop, passive_observer
from dpexp.core import engine as eng
from dpexp.core import loop, stepping
from dpexp.core.problem import build_problem, plant_vector
from dpexp.core.signals import units
from dpexp.numerics.layout import (
    BUILTIN,
    LAYOUTS,
    LOAD_INDEX,
    LOG,
    MEMORY_PAIR,
    PLANT,
    SCRATCH,
    STATE,
    WAVE_ROWS,
    WAVE_TABLE,
    WORK,
    Layout,
)
from dpexp.physics import kernels_waves
from dpexp.physics.loads import bias, crossflow, current, drift, memory, wind
from tests.conftest import MSS_DIR

ALL_ON = ["sea=state3", "sensors=paper", "ship.crossflow=true", "sim.duration=2", "sim.log_dt=0.5"]


BUILTIN_MODULES = (bias, drift, wind, current, crossflow, memory)
COMPONENT_LAYOUTS = {f"{m.__name__}.{k}": getattr(m, k) for m in (nn, open_loop, *BUILTIN_MODULES)
                     for k in ("PARAMS", "STATE", "WORK")}


@pytest.mark.parametrize("name", [*LAYOUTS, *COMPONENT_LAYOUTS])
@pytest.mark.parametrize("n", [0, 1, 7])
def test_each_layout_tiles_its_vector_without_gap_or_overlap(name, n):
    lay = {**LAYOUTS, **COMPONENT_LAYOUTS}[name]
    if lay.size(**{t: 0 for t in lay.tail}) == 0 and not lay.tail:
        assert lay.names == ()  # a component without state or work
        return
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
    for module in (nn, open_loop, passive_observer, *BUILTIN_MODULES, kernels_waves, loop, stepping):
        for key, value in vars(module).items():
            if key[:2] in ("P_", "W_", "C_", "R_", "X_", "L_", "A_", "H_", "M_", "O_", "T_", "Z_", "S_",
                           "K_", "E_", "B_", "I_") \
                    or key.startswith(("WS_", "SC_", "PB_", "XB_", "WB_")):
                assert type(value) is int, (module.__name__, key)
    assert PLANT.offset("D") == loop.P_D and nn.PARAMS.offset("rbf_K") == nn.R_K
    assert wind.PARAMS.offset("CDt") == wind.P_CDT and memory.PARAMS.offset("index") == memory.P_INDEX
    assert [SCRATCH.offset(n) for n in BUILTIN.names] == [loop.W_BIAS, loop.W_DRIFT, loop.W_WIND, loop.W_CUR,
                                                          loop.W_XFLOW, loop.W_MEM]
    assert LOG.offset("law") == loop.L_LAW and STATE.offset("law") == loop.X_LAW
    assert nn.STATE.offset("theta") == nn.S_THETA and nn.WORK.offset("beta") == nn.K_BETA
    assert WAVE_ROWS.offset("drift_slope") == kernels_waves.WS_MDS
    # every log column has its constant in the logger
    logged = {v for k, v in vars(loop).items() if k.startswith("L_")}
    tails = {"law": 1, "loads": 1, "actuator": 1, "observer": 1}
    later = {LOG.offset(t, **tails) for t in ("loads", "actuator", "observer")}  # reached from L_LAW
    assert logged == {off for _, off, _ in LOG.fields(**tails)} - later


def test_tail_fields_need_their_sizes_and_packing_checks_sizes():
    assert STATE.offset("law") == STATE.fixed  # the first tail field: a compile-time offset
    with pytest.raises(TypeError, match="law"):
        STATE.offset("builtin")
    assert STATE.offset("builtin", law=6) == STATE.fixed + 6
    assert STATE.size(law=4, builtin=5, loads=2, observer=3, actuator=1) == STATE.fixed + 4 + 5 + 2 + 3 + 1
    with pytest.raises(ValueError, match="'nu' holds 3 values, got 2"):
        STATE.pack({"nu": [1.0, 2.0]}, law=0, builtin=0, loads=0, observer=0, actuator=0)
    with pytest.raises(ValueError, match="fields not given"):
        PLANT.pack({"D": np.zeros(9)}, complete=True)
    with pytest.raises(KeyError):
        PLANT.offset("Dmat")
    with pytest.raises(ValueError, match="duplicate"):
        Layout(("a", 1), ("a", 2))
    with pytest.raises(ValueError, match="positive"):
        Layout(("a", 0))
    x = STATE.pack({"eta": [1, 2, 3], "builtin": [7, 8]}, law=3, builtin=2, loads=0, observer=0, actuator=0)
    parts = STATE.unpack(x, law=3, builtin=2, loads=0, observer=0)  # the one unknown tail size is inferred
    assert list(parts["builtin"]) == [7, 8] and list(parts["eta"]) == [1, 2, 3] and parts["law"].size == 3


@pytest.mark.parametrize("law", ["proposed", "baseline", "open_loop"])
def test_packers_produce_the_declared_sizes_and_named_contents(law):
    cfg = validate(compose([*ALL_ON, f"controller={law}"]))
    field, model = wave_field(cfg)
    prob = build_problem(cfg, field, model)
    pp = plant_vector(cfg)
    assert pp.shape == (PLANT.size(),)
    np.testing.assert_allclose(PLANT.get(pp, "Minv").reshape(3, 3) @ np.array(cfg.ship.M), np.eye(3),
                               atol=1e-12)
    own = _builtin(prob)
    assert prob.builtin.names == BUILTIN.names
    _assert_loop_slices(prob)
    _assert_builtin_packed(cfg, own)
    law_ = prob.law
    comp = law_.component
    assert law_.params.shape == (comp.PARAMS.size(**law_.tails.get("PARAMS", {})),)
    assert law_.work_size == comp.WORK.size(**law_.tails.get("WORK", {}))
    if law == "open_loop":
        np.testing.assert_array_equal(comp.PARAMS.get(law_.params, "tau"), cfg.controller.tau)
        assert law_.x0.size == 0 and law_.wlog.size == 0
    else:
        n_l = cfg.controller.nodes
        f = nn.PARAMS.unpack(law_.params, **nn.tails(n_l)["PARAMS"])
        np.testing.assert_array_equal(f["K2"], cfg.controller.K2)
        assert f["rbf_K"].shape == (n_l,) and f["robust"][0] == (law == "proposed")
        np.testing.assert_array_equal(f["centers"].reshape(n_l, 6)[[0, -1]],
                                      [cfg.controller.center_low, cfg.controller.center_high])
        xl = nn.STATE.unpack(law_.x0, **nn.tails(n_l)["STATE"])
        assert xl["delta_hat"][0] == (cfg.controller.delta_hat0 if law == "proposed" else 0.0)
        assert list(law_.wlog) == [0, 1, 2]  # alpha1_dot, the first three entries of WORK
    x0 = STATE.unpack(prob.x0, law=law_.x0.size, builtin=bias.STATE.size(), loads=0, observer=0, actuator=0)
    np.testing.assert_allclose(x0["eta"], np.array(cfg.sim.eta0) * [1, 1, np.pi / 180])
    np.testing.assert_allclose(x0["builtin"], np.array(cfg.sea.bias.b0) * 1e3)  # the bias's b only
    np.testing.assert_array_equal(x0["law"], law_.x0)
    assert prob.plant.w_tab.shape[2] == WAVE_TABLE.size()
    work, wstate, wphase = eng.workspace(prob)
    assert work.shape[0] == WORK.size() and wstate.shape[0] == WAVE_ROWS.size()


def _assert_builtin_packed(cfg, own: dict) -> None:
    """The built-in loads' packed numbers against the config (the numpy reference's twins use them)."""
    from dpexp.physics.bias import noise_gain
    from dpexp.physics.current import current_velocity
    from dpexp.physics.wind import BLENDERMANN, RHO_AIR, wind_velocity_towards

    sea, ship = cfg.sea, cfg.ship
    assert sea.bias.enabled and sea.wind.speed > 0 and sea.current.speed > 0  # every load has numbers here
    (bp, bx), (wp, _), (cp, _), (xp, _) = (own[n] for n in ("bias", "wind", "current", "crossflow"))
    np.testing.assert_allclose(bx["b"], np.array(sea.bias.b0) * 1e3)
    np.testing.assert_allclose(bp["T_inv"], 1.0 / np.array(sea.bias.T), rtol=1e-15)
    np.testing.assert_allclose(bp["E_b"], noise_gain(np.array(sea.bias.std) * 1e3, np.array(sea.bias.T)))
    beta = wind_velocity_towards(sea.wind.speed, sea.wind.direction, sea.wind.convention)
    coef, areas = BLENDERMANN[ship.wind.vessel_type], ship.wind
    assert (wp["speed"][0], wp["beta"][0], wp["rho_air"][0]) == (sea.wind.speed, beta, RHO_AIR)
    np.testing.assert_allclose([wp["cos"][0], wp["sin"][0]], [np.cos(beta), np.sin(beta)], rtol=1e-15)
    assert [wp[k][0] for k in ("AF", "AL", "sL", "Loa")] == [areas.AF, areas.AL, areas.sL, areas.Loa]
    assert [wp[k][0] for k in ("CDt", "CDl_bow", "CDl_stern", "delta")] == list(coef)
    np.testing.assert_array_equal(cp["D"].reshape(3, 3), ship.D)
    np.testing.assert_array_equal(cp["v_c"], current_velocity(sea.current.speed, sea.current.direction))
    hull = [1.0, ship.Lpp, ship.B, ship.T, ship.crossflow_cd]  # ALL_ON: the cross-flow drag on
    assert [xp[k][0] for k in ("on", "Lpp", "B", "T", "cd")] == hull


def _assert_loop_slices(prob) -> None:
    """The loop's compile-time starts of the built-in loads' slices (PB_, XB_, WB_) are the packed index's,
    and the last load reaches to the vectors' ends."""
    idx, own = prob.builtin.index, prob.builtin
    for col, starts, size in (("p0", loop.PB, own.params.size), ("x0", loop.XB, own.x0.size),
                              ("w0", loop.WB, own.work_size)):
        assert list(idx[:, LOAD_INDEX.offset(col)]) == list(starts), col
        assert idx[-1, LOAD_INDEX.offset(col.replace("0", "1"))] == size


def _builtin(prob) -> dict[str, tuple[dict, dict]]:
    """Each built-in load's (parameters, initial state) by field, from its slices of Problem.builtin."""
    out, loads = {}, prob.builtin
    for name, comp, t in zip(loads.names, loads.components, loads.tails, strict=True):
        p, x, _ = loads.slices(name)
        out[name] = (comp.PARAMS.unpack(loads.params[p], **t.get("PARAMS", {})),
                     comp.STATE.unpack(loads.x0[x], **t.get("STATE", {})))
    return out


def test_memory_index_and_state_sizes_with_fluid_memory():
    if not (MSS_DIR / "supply.mat").is_file():
        pytest.skip(f"MSS vessel files not found in {MSS_DIR}")
    from dpexp.apps.runner import hydro_db

    cfg = validate(compose([f"ship.hydro_file={MSS_DIR / 'supply.mat'}", "ship.fluid_memory=true",
                            "ship.matrices=memory", "sim.duration=1"]))
    fit = hydro_db(cfg.ship.hydro_file).fluid_memory
    params, x0, tails = memory.pack(memory.Config(fit=fit), None)
    q = memory.PARAMS.unpack(params, **tails["PARAMS"])
    idx = q["index"].reshape(-1, MEMORY_PAIR.size()).astype(int)
    assert idx.shape[0] == len(fit.pairs) == q["pairs"][0]
    orders, offsets = idx[:, MEMORY_PAIR.offset("order")], idx[:, MEMORY_PAIR.offset("offset")]
    assert list(offsets) == list(np.cumsum(orders) - orders) and orders.sum() == q["B"].size == x0.size
    assert q["A"].size == (orders**2).sum() == q["a_size"][0]
    _, prob = prepare(cfg)
    _assert_loop_slices(prob)
    assert prob.x0.size == STATE.size(law=prob.law.x0.size, builtin=bias.STATE.size() + x0.size, loads=0,
                                      observer=0, actuator=0)


def test_every_log_column_is_written_and_every_logged_signal_has_a_name_and_units():
    """The log starts as NaN: after a short run with every part modelled, no column may be left NaN, in
    the engine or in the numpy reference; every field of LOG and every signal of a run has units."""
    from dpexp.core.reference import integrate_reference

    cfg, prob = prepare(validate(compose(ALL_ON)))
    traj = eng.integrate(prob)
    ref = integrate_reference(cfg, prob.waves)
    assert set(traj.signals) == set(ref.signals)
    named = {n for n in LOG.names if n not in LOG.tail} | {"time"}
    named |= {f"controller/{n}" for n in ("alpha1_dot", "theta", "delta_hat")}
    assert set(traj.signals) == named
    for name, data in traj.signals.items():
        assert data.shape[0] == 5 and not np.isnan(data).any(), name
        scale = max(np.abs(ref.signals[name]).max(), 1e-300)
        np.testing.assert_allclose(data, ref.signals[name], rtol=1e-9, atol=1e-9 * scale, err_msg=name)
    unit = units(prob)
    written = signals(cfg, prob, traj.signals)
    assert set(traj.signals) <= set(written)  # all parts modelled: every logged signal is written
    for name in written:  # the ship's M and D mix kg, kg m and kg m^2: their long_name says so
        assert name.startswith("ship/") or (isinstance(unit.get(name), str) and unit[name]), name


def test_delta_hat_is_in_newtons():
    """h_r = -z2 delta_hat^2 / (delta_hat ||z2|| + rho) is a force (eq. 24): delta_hat is in N."""
    from dpexp.core.metrics import UNITS as METRIC_UNITS

    assert nn.SIGNALS["delta_hat"].units == "N" and METRIC_UNITS["delta_hat_final"] == "N"


def test_fixed_starts_of_the_built_in_loads_need_fixed_sizes_but_the_last():
    """dpexp.core.loop reaches the built-in loads' slices by compile-time starts: only the last load may have
    tail fields (the fluid memory's run-sized fits)."""
    from dpexp.numerics.layout import fixed_starts

    assert fixed_starts((bias, wind, memory), "PARAMS") == (0, bias.PARAMS.size(), bias.PARAMS.size()
                                                             + wind.PARAMS.size())
    with pytest.raises(TypeError, match="only the last"):
        fixed_starts((memory, bias), "PARAMS")
