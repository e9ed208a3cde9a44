"""Environment loads against their expected magnitudes, the compiled kernels against the numpy models,
and the plant fidelity recorded in the run file."""

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dpexp import compose, simulate
from dpexp.config.validation import validate
from dpexp.core.problem import build_problem
from dpexp.numerics.layout import ENV, PLANT
from dpexp.physics.loads import crossflow, wind
from dpexp.physics.wind import BLENDERMANN, wind_force

# on one pytest-xdist worker: its module fixtures are computed once
pytestmark = pytest.mark.xdist_group("environment")

AT_REST = ["sim.eta0=[0,0,0]", "sim.duration=1", "sensors=ideal", "sea.waves.enabled=false",
           "sea.bias.enabled=false", "controller=open_loop"]


def test_current_through_the_design_damping_has_the_expected_magnitude():
    """0.1 m/s towards 350 deg through D = B(0.105) + Bv (dpexp/conf/ship/supply.yaml): D times the current
    in body axes at heading 0 is about 13 kN / -1.4 kN."""
    res = simulate(compose([*AT_REST, "sea.wind.speed=0"]))
    cur = res["disturbance_parts/current"][0]
    np.testing.assert_allclose(cur[:2], [12.79e3, -1.437e3], rtol=2e-3)
    np.testing.assert_allclose(res["disturbance"][0], cur, rtol=1e-12)


def test_wind_at_2_65_m_s_has_the_expected_magnitudes():
    """Supply, heading 0, 2.65 m/s: about 0.6-0.8 kN / 2 kN / 20-40 kN m (sign by convention)."""
    for convention in ("towards", "from"):
        res = simulate(compose([*AT_REST, "sea.current.speed=0", f"sea.wind.convention={convention}"]))
        X, Y, N = np.abs(res["disturbance_parts/wind"][0])
        assert 0.5e3 < X < 0.9e3 and 1.5e3 < Y < 2.5e3 and 15e3 < N < 45e3, (convention, X, Y, N)


@pytest.fixture(scope="module")
def supply():
    cfg = validate(compose(["sea.current.speed=0"]))
    return cfg.ship.wind, build_problem(cfg)


finite = {"allow_nan": False, "allow_subnormal": False}


def _params(prob, name: str) -> np.ndarray:
    """A copy of the built-in load ``name``'s parameters (its slice of Problem.builtin's)."""
    return prob.builtin.params[prob.builtin.slices(name)[0]].copy()


def _env(prob, psi: float) -> np.ndarray:
    """The loads' ENV at heading psi: the current's body-frame velocity, no bias noise, no drift."""
    v_c = PLANT.get(prob.plant.pp, "v_c")
    c, s = np.cos(psi), np.sin(psi)
    return ENV.pack({"nu_c": [c * v_c[0] + s * v_c[1], -s * v_c[0] + c * v_c[1], 0.0]})


@settings(max_examples=200, deadline=None)
@given(psi=st.floats(-np.pi, np.pi, **finite), u=st.floats(-2, 2, **finite), v=st.floats(-2, 2, **finite),
       direction=st.floats(0, 360, **finite), speed=st.floats(0, 20, **finite))
def test_compiled_wind_equals_the_numpy_model(supply, psi, u, v, direction, speed):
    areas, prob = supply
    p = _params(prob, "wind")
    beta = np.deg2rad(direction)
    for name, value in (("speed", speed), ("cos", np.cos(beta)), ("sin", np.sin(beta)), ("beta", beta)):
        wind.PARAMS.put(p, name, value)
    eta, nu, f = np.array([0.0, 0.0, psi]), np.array([u, v, 0.0]), np.zeros(3)
    wind.load(p, np.zeros(0), np.zeros(0), np.zeros(0), eta, nu, np.cos(psi), np.sin(psi), _env(prob, psi), f)
    ref = wind_force(nu, psi, speed, beta, BLENDERMANN[areas.vessel_type], areas.AF, areas.AL, areas.sL,
                     areas.Loa)
    np.testing.assert_allclose(f, ref, rtol=1e-9, atol=1e-9)


def test_wind_is_port_starboard_symmetric():
    coef = BLENDERMANN["offshore_supply"]
    for beta in np.deg2rad([20, 60, 100, 150]):
        a = wind_force(np.zeros(3), 0.0, 10.0, beta, coef, 250, 900, 5.0, 82.8)
        b = wind_force(np.zeros(3), 0.0, 10.0, -beta, coef, 250, 900, 5.0, 82.8)
        np.testing.assert_allclose(a * [1, -1, -1], b, rtol=1e-12)


@pytest.mark.parametrize("source,model", [("mat", "mss:semisub.mat"), ("null", "builtin"),
                                          ("default", "mss:semisub.h5")])
def test_example2_runs_with_and_without_the_mss_file(source, model, mss_dir, tmp_path):
    extra = {"mat": [f"ship.hydro_file={mss_dir / 'semisub.mat'}"], "null": ["ship.hydro_file=null"],
             "default": []}[source]  # default: the shipped dpexp:semisub
    res = simulate(compose(["experiment=example2", "sim.duration=50", *extra]))
    assert res.status == "ok"
    assert res.attrs["wave_model"].startswith(model)
    assert np.abs(res["eta_wf"]).max() > 0 and np.abs(res["disturbance_parts/drift"]).max() > 0


def test_ship_matrices_from_the_mss_file(mss_dir):
    """ship.matrices=lf reads MRB + A(0.105), B(0.105) + Bv: the supply config's numbers; dp_block MSS's DP
    block (the values in dpexp/conf/ship/supply.yaml's comments)."""
    file = f"ship.hydro_file={mss_dir / 'supply.mat'}"
    lf = simulate(compose([*AT_REST, file, "ship.matrices=lf"]))
    dp = simulate(compose([*AT_REST, file, "ship.matrices=dp_block"]))
    np.testing.assert_allclose(json.loads(lf.attrs["M"])[1][2], -4.0592e7, rtol=1e-4)
    np.testing.assert_allclose(json.loads(dp.attrs["D"])[1][1], 1.1639e6, rtol=1e-4)


def test_crossflow_drag_is_odd_and_matches_its_integral():
    """Pure sway: Y = -0.5 rho T C_D L |v| v exactly, N = 0 by symmetry; pure yaw: Y = 0, N odd in r."""
    from dpexp.physics.current import RHO_WATER, crossflow_drag

    L, B, T, cd = 82.8, 19.2, 6.0, 0.7
    f = crossflow_drag(np.array([0.0, 0.3, 0.0]), L, B, T, cd)
    np.testing.assert_allclose(f, [0.0, -0.5 * RHO_WATER * T * cd * L * 0.09, 0.0], atol=1e-6)
    g = crossflow_drag(np.array([0.0, 0, 0.01]), L, B, T, cd)
    h = crossflow_drag(np.array([0.0, 0, -0.01]), L, B, T, cd)
    assert abs(g[1]) < 1e-6 and g[2] < 0 and np.isclose(g[2], -h[2])
    # pure yaw: N = -0.5 rho T C_D r|r| int x^2 |x| dx = -0.5 rho T C_D r|r| L^4 / 32; 20 midpoint strips
    # fall 0.5 % short of the integral
    np.testing.assert_allclose(g[2], -0.5 * RHO_WATER * T * cd * 1e-4 * L**4 / 32, rtol=1e-2)


@settings(max_examples=100, deadline=None)
@given(u=st.floats(-2, 2, **finite), v=st.floats(-2, 2, **finite), r=st.floats(-0.05, 0.05, **finite),
       psi=st.floats(-np.pi, np.pi, **finite))
def test_compiled_crossflow_equals_the_numpy_model(u, v, r, psi):
    from dpexp.physics.current import crossflow_drag, relative_velocity

    cfg = _CROSSFLOW[0]
    prob = _CROSSFLOW[1]
    eta, nu, f, e = np.array([0.0, 0.0, psi]), np.array([u, v, r]), np.zeros(3), np.zeros(0)
    crossflow.load(_params(prob, "crossflow"), e, e, e, eta, nu, np.cos(psi), np.sin(psi), _env(prob, psi), f)
    nu_r = relative_velocity(nu, psi, PLANT.get(prob.plant.pp, "v_c"))
    ref = crossflow_drag(nu_r, cfg.ship.Lpp, cfg.ship.B, cfg.ship.T, cfg.ship.crossflow_cd)
    np.testing.assert_allclose(f, ref, rtol=1e-10, atol=1e-8)


_cf = validate(compose(["ship.crossflow=true"]))
_CROSSFLOW = (_cf, build_problem(_cf))
