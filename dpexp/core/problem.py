"""From a validated config to the numeric problem the engine integrates: SI arrays, once per run.

Degrees and kN exist only in the config; everything here is SI and radians.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from dpexp.config.checks import batch_size
from dpexp.config.schema import Config
from dpexp.core.parts import (
    Actuator,
    Law,
    Loads,
    Observer,
    Sensor,
    actuator_problem,
    builtin_problem,
    law_problem,
    loads_problem,
    observer_problem,
    sensor_problem,
)
from dpexp.core.wiring import loop_for
from dpexp.numerics.layout import LOG, OBSERVER_INDEX, PLANT, STATE, WAVE_TABLE
from dpexp.physics.current import current_velocity


class Plant(NamedTuple):
    """Plant and environment parameters for the compiled kernels (SI)."""

    pp: np.ndarray  # the flat plant vector, layout dpexp.numerics.layout.PLANT
    loads_p: np.ndarray  # the built-in loads' parameters, concatenated (Problem.builtin)
    loads_i: np.ndarray  # their index (rows BUILTIN, columns LOAD_INDEX)
    w_omega: np.ndarray
    w_dir: np.ndarray
    w_cos: np.ndarray
    w_sin: np.ndarray
    w_amp: np.ndarray
    w_phase: np.ndarray
    w_k: np.ndarray
    w_pos: np.ndarray  # Psi_k / dh: the component's direction in heading-grid steps
    w_tab: np.ndarray  # (K, Nh, WAVE_TABLE.size()): Re H, Im H, drift (surge, sway, yaw each)
    w_dh: float
    w_newman: bool


@dataclass(frozen=True)
class Problem:
    """Everything one run needs, in SI."""

    plant: Plant
    sensor: Sensor
    law: Law
    builtin: Loads  # the built-in loads (dpexp.physics.loads), in BUILTIN order
    loads: Loads  # the extra loads
    actuator: Actuator
    observer: Observer
    loop: object  # the module whose run_block calls these components (dpexp.core.wiring.loop_for)
    x0: np.ndarray
    eta_d: np.ndarray
    band: np.ndarray
    dt: float
    n_steps: int
    log_every: int
    max_pos: float
    max_vel: float
    seed: int
    waves: object | None  # dpexp.physics.wave_field.WaveField, or None
    wave_model: str
    batch: int = 0  # points per lockstep batch (sim.batch; 0: off): dpexp.core.batch

    @property
    def log_size(self) -> int:
        """Columns of the engine's log: LOG's fixed fields, the law's logged work entries, the extra loads'
        forces and logged work entries, the actuator stage's and the observer's columns."""
        return LOG.size(**log_tails(self.law, self.loads, self.actuator, self.observer))


def log_tails(law: Law, loads: Loads, act: Actuator, obs: Observer) -> dict[str, int]:
    """The sizes of LOG's tail fields for these components."""
    return {"law": law.wlog.shape[0], "loads": 3 * len(loads.names) + loads.wlog.size,
            "actuator": 0 if act.ideal else 3 + act.wlog.size, "observer": obs.x0.size + obs.wlog.size}


def plant_vector(cfg: Config) -> np.ndarray:
    """The plant parameters of a validated config in the layout dpexp.numerics.layout.PLANT: M^-1, D and
    the earth-fixed current (the loads' own numbers are their PARAMS)."""
    ship, cur = cfg.ship, cfg.sea.current
    return PLANT.pack({"Minv": np.linalg.inv(np.array(ship.M, float)), "D": np.array(ship.D, float),
                       "v_c": current_velocity(cur.speed, cur.direction)}, complete=True)


def _plant(cfg: Config, field, builtin: Loads) -> Plant:
    return Plant(plant_vector(cfg), builtin.params, builtin.index, *_wave_arrays(field))


_WAVE_ARRAYS: dict[int, tuple] = {}  # id(field) -> (field, arrays): the points of a grid share a field


def _wave_arrays(field) -> tuple:
    """The wave field as the kernels want it (cached per field object, which the cache keeps alive)."""
    hit = _WAVE_ARRAYS.get(id(field))
    if hit is not None and hit[0] is field:
        return hit[1]
    arrays = _build_wave_arrays(field)
    if len(_WAVE_ARRAYS) >= 8:
        _WAVE_ARRAYS.pop(next(iter(_WAVE_ARRAYS)))
    _WAVE_ARRAYS[id(field)] = (field, arrays)
    return arrays


def _build_wave_arrays(field) -> tuple:
    """Per-component arrays and one (K, Nh, WAVE_TABLE.size()) table of Re H, Im H and drift."""
    if field is None:
        z = np.zeros(0)
        return z, z, z, z, z, z, z, z, np.zeros((0, 1, WAVE_TABLE.size())), 1.0, False
    c = field.components
    n_h = len(field.headings)
    dh = 2.0 * np.pi / n_h
    if not np.allclose(field.headings, dh * np.arange(n_h)):
        raise ValueError("the wave field's heading grid must be uniform over [0, 2 pi) from 0")
    tab = np.zeros((WAVE_TABLE.size(), len(c.omega), n_h))
    for name, part in (("re", field.rao_re), ("im", field.rao_im), ("drift", field.drift)):
        tab[WAVE_TABLE.slice(name)] = part  # (3, K, Nh) each
    arr = np.ascontiguousarray
    return (arr(c.omega), arr(c.direction), np.cos(c.direction), np.sin(c.direction), arr(c.amplitude),
            arr(c.phase), arr(c.wavenumber), np.mod(c.direction, 2.0 * np.pi) / dh,
            arr(np.transpose(tab, (1, 2, 0))), dh, bool(field.newman))


def build_problem(cfg: Config, field=None, wave_model: str = "none", memory=None) -> Problem:
    """The numeric problem of a validated config; ``field`` is the run's wave field (or None),
    ``memory`` its fluid-memory fit (a dpexp.physics.hydro.FluidMemory, or None).

    State x: layout dpexp.numerics.layout.STATE (eta, nu, the law's state, the built-in loads' states
    (the bias b, the fluid-memory states), the extra loads' states, the observer's state, the actuator
    stage's state).
    """
    sim = cfg.sim
    deg = np.array([1.0, 1.0, np.pi / 180])
    law, loads, act, obs = law_problem(cfg), loads_problem(cfg), actuator_problem(cfg), observer_problem(cfg)
    builtin = builtin_problem(cfg, memory)
    parts = {"law": law.x0, "builtin": builtin.x0, "loads": loads.x0, "observer": obs.x0, "actuator": act.x0}
    tail = {name: part.size for name, part in parts.items()}
    x0 = STATE.pack({"eta": np.array(sim.eta0) * deg, "nu": np.array(sim.nu0) * deg, **parts}, **tail)
    obs.index[OBSERVER_INDEX.offset("base")] = STATE.offset("observer", **tail)
    obs.index[OBSERVER_INDEX.offset("log")] = LOG.offset("observer", **log_tails(law, loads, act, obs))
    sensor = sensor_problem(cfg)
    n_steps = int(round(sim.duration / sim.dt))
    log_every = int(round(sim.log_dt / sim.dt))
    columns = LOG.size(**log_tails(law, loads, act, obs)) + law.x0.size + 1  # dpexp.config.budget.log_bytes
    log_bytes = 8.0 * (n_steps // log_every + 1) * columns
    return Problem(_plant(cfg, field, builtin), sensor, law, builtin, loads, act, obs,
                   loop_for(law.component, loads.components, act.component, obs.component,
                            sensor.component), x0,
                   np.array(sim.eta_d) * deg, np.array(sim.settle_band) * deg,
                   sim.dt, n_steps, log_every, sim.max_position, sim.max_velocity,
                   sim.seed, field, wave_model, batch_size(sim.batch, log_bytes))
