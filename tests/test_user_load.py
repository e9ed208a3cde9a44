"""An environmental load of a user's own, outside the package: the README's example run from a fresh
folder, two loads (one with its own state) in the engine against the numpy reference, and bad load
entries as one-line errors."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

from dpexp.config.validation import ConfigError, validate
from tests.conftest import assert_one_line_error
from tests.test_user_law import readme_blocks, write_files

LAG = '''"""A test load with a state: a force that follows -K eta through a first-order lag of time T."""
from dataclasses import dataclass

from numba import njit

from dpexp.numerics import Layout

ROLE = "load"


@dataclass
class Config:
    K: list[float]
    T: float = 20.0


PARAMS = Layout(("K", 3), ("T", 1))
STATE = Layout(("f", 3))
WORK = Layout()
SIGNALS = {}


def pack(cfg, ship):
    return PARAMS.pack({"K": cfg.K, "T": cfg.T}), STATE.pack({"f": [1.0e4, -2.0e4, 3.0e5]})


@njit(cache=True)
def load(p, x, dx, w, eta, nu, c, s, nu_c, f):
    for i in range(3):
        dx[i] = (-p[i] * eta[i] - x[i]) / p[3]
        f[i] = x[i] + 1.0e3 * nu_c[i]
'''


def _env() -> dict:
    return {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}"}


@pytest.mark.slow
def test_readme_load_example_runs_from_a_fresh_folder(tmp_path):
    files, run = readme_blocks("## Your own load")
    write_files(tmp_path, files)
    out = subprocess.run(["bash", "-euo", "pipefail", "-c", run], cwd=tmp_path, env=_env(),
                         capture_output=True, text=True, timeout=900)
    assert out.returncode == 0, out.stderr[-2000:]
    with h5py.File(tmp_path / "runs" / "moored" / "run.h5", "r") as f:
        eta, force = f["eta"][()], f["disturbance_parts/mooring"][()]
        assert list(f["disturbance_parts/mooring"].attrs["component_units"]) == ["N", "N", "N m"]
        np.testing.assert_allclose(f["loads/mooring/offset"][()], eta, atol=1e-12)
        np.testing.assert_allclose(f["disturbance"][()], force, rtol=1e-12)  # calm sea: the only load
    c, s = np.cos(eta[:, 2]), np.sin(eta[:, 2])
    fx, fy = -2.0e4 * eta[:, 0], -2.0e4 * eta[:, 1]
    np.testing.assert_allclose(force[:, 0], c * fx + s * fy, rtol=1e-9, atol=1e-6)
    np.testing.assert_allclose(force[:, 2], -1.0e7 * eta[:, 2], rtol=1e-9, atol=1e-6)
    assert abs(eta[-1, 0]) < abs(eta[0, 0])  # the spring pulls the ship towards the anchor


def _two_loads(tmp_path: Path, monkeypatch) -> list[str]:
    files, _ = readme_blocks("## Your own load")
    write_files(tmp_path, files)
    (tmp_path / "lag.py").write_text(LAG)
    (tmp_path / "conf" / "loads" / "lag.yaml").write_text(
        "lag:\n  component: lag.py\n  K: [1.0e4, 2.0e4, 3.0e6]\n  T: 15.0\n")
    monkeypatch.chdir(tmp_path)
    return ["+loads=[mooring,lag]", "sea=state3", "sensors=paper", "sim.duration=60"]


@pytest.mark.slow
def test_two_loads_with_state_agree_with_the_numpy_reference(tmp_path, monkeypatch):
    from dpexp.apps.api import compose
    from dpexp.apps.runner import prepare
    from dpexp.core import engine
    from dpexp.core.reference import integrate_reference

    cfg, prob = prepare(validate(compose(_two_loads(tmp_path, monkeypatch))))
    assert prob.loads.names == ("lag", "mooring") and prob.loads.x0.size == 3
    traj, ref = engine.integrate(prob), integrate_reference(cfg, prob.waves)
    assert set(traj.signals) == set(ref.signals)
    assert {"disturbance_parts/lag", "disturbance_parts/mooring", "loads/mooring/offset"} <= set(traj.signals)
    for name, data in traj.signals.items():
        scale = max(np.abs(ref.signals[name]).max(), 1e-300)
        np.testing.assert_allclose(data, ref.signals[name], rtol=1e-9, atol=1e-9 * scale, err_msg=name)
    np.testing.assert_allclose(traj.x, ref.x, rtol=1e-9, atol=1e-9 * np.abs(ref.x).max())
    parts = sum(traj.signals[f"disturbance_parts/{p}"] for p in
                ("bias", "drift", "wind", "current", "lag", "mooring"))
    np.testing.assert_allclose(traj.signals["disturbance"], parts, rtol=1e-12, atol=1e-6)


@pytest.mark.parametrize("override,pattern", [
    ("+loads.wind.component=mooring.py", "loads.wind: not allowed as a load name"),
    ("+loads.m.K=[1,1,1]", "loads.m.component: missing"),
    ("+loads.m.component=nowhere.py", "loads.m.component: .*nowhere.py: cannot be read"),
    ("+loads.m.component=dpexp.control.nn", "loads.m.component: dpexp.control.nn: ROLE is 'law'"),
])
def test_bad_load_entries_are_one_line_errors(tmp_path, monkeypatch, override, pattern):
    files, _ = readme_blocks("## Your own load")
    write_files(tmp_path, files)
    monkeypatch.chdir(tmp_path)
    assert_one_line_error([override], pattern)


def test_a_load_number_must_be_finite(tmp_path, monkeypatch):
    from dpexp.apps.api import compose

    files, _ = readme_blocks("## Your own load")
    write_files(tmp_path, files)
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ConfigError, match=r"loads.mooring.K\[1\]: nan is not allowed; allowed: a finite"):
        validate(compose(["+loads=mooring", "++loads.mooring.K=[1,nan,1]"]))


def test_an_extra_load_beside_d_is_a_one_line_error(tmp_path, monkeypatch):
    """IN_DISTURBANCE = False is the built-in fluid memory's: an extra load's force is part of d."""
    from dpexp.apps.api import compose

    (tmp_path / "lag.py").write_text(LAG + "\nIN_DISTURBANCE = False\n")
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ConfigError, match="loads.lag.component: lag.py: IN_DISTURBANCE = False is not "):
        validate(compose(["+loads.lag.component=lag.py", "+loads.lag.K=[1,1,1]"]))
