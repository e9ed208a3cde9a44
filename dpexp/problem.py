"""From a validated config to the numeric problem the engine integrates: SI arrays, once per run.

Degrees and kN exist only in the config; everything here is SI and radians.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import NamedTuple

import numpy as np
from scipy import signal

from dpexp.control.rbf import rbf_centers
from dpexp.environment.bias import noise_gain
from dpexp.environment.current import current_velocity
from dpexp.environment.wind import BLENDERMANN, RHO_AIR, wind_velocity_towards
from dpexp.kernels import (
    LAW_BASELINE,
    LAW_OPEN,
    LAW_PROPOSED,
    P_SIZE,
    R_IH2,
    R_K,
    R_LIMIT,
    R_LKMAX,
    R_LOW,
    R_STEP,
)
from dpexp.schema import Config, OpenLoopConfig, ProposedConfig

LAWS = {"open_loop": LAW_OPEN, "proposed": LAW_PROPOSED, "baseline": LAW_BASELINE}


class Plant(NamedTuple):
    """Plant and environment parameters for the compiled kernels (SI)."""

    pp: np.ndarray  # the flat plant vector, layout dpexp.kernels.P_*
    w_omega: np.ndarray
    w_dir: np.ndarray
    w_cos: np.ndarray
    w_sin: np.ndarray
    w_amp: np.ndarray
    w_phase: np.ndarray
    w_k: np.ndarray
    w_pos: np.ndarray  # Psi_k / dh: the component's direction in heading-grid steps
    w_tab: np.ndarray  # (K, Nh, 9): Re H, Im H (surge, sway, yaw), drift (surge, sway, yaw)
    w_dh: float
    w_newman: bool
    fm_idx: np.ndarray  # (P, 5) int: DOF i, DOF j, state offset, order n, offset of A in fm_A
    fm_A: np.ndarray  # the pairs' A_r, row-major, concatenated
    fm_B: np.ndarray  # the pairs' B_r, concatenated (one entry per state)
    fm_C: np.ndarray  # the pairs' C_r, concatenated (one entry per state)


class Sensors(NamedTuple):
    """The measurement chain: noise, the discretised filter per channel, and whether it is used."""

    sampled: bool
    wave_on: float
    noise_std: np.ndarray  # m, m, rad
    Ad: np.ndarray  # (3, n, n)
    Bd: np.ndarray  # (3, n)
    Cd: np.ndarray  # (3, n)
    Dd: np.ndarray  # (3,)


@dataclass(frozen=True)
class Problem:
    """Everything one run needs, in SI."""

    plant: Plant
    sens: Sensors
    ctl: np.ndarray
    centers: np.ndarray
    widths: np.ndarray
    x0: np.ndarray
    xf0: np.ndarray
    eta_d: np.ndarray
    band: np.ndarray
    dt: float
    n_steps: int
    log_every: int
    max_pos: float
    max_vel: float
    seed: int
    waves: object | None  # dpexp.environment.wave_field.WaveField, or None
    wave_model: str


def filter_chain(lowpass_T: float, notch: bool, num: list[float], den: list[float], dt: float):
    """See :func:`_filter_chain`; cached, since every point of a grid shares its filters."""
    return _filter_chain(float(lowpass_T), bool(notch), tuple(num), tuple(den), float(dt))


@lru_cache(maxsize=32)
def _filter_chain(lowpass_T: float, notch: bool, num: tuple, den: tuple, dt: float):
    """Low-pass (eq. 34) then notch (eq. 35) as one SISO system, discretised exactly (zero-order hold).

    Returns (Ad, Bd, Cd, Dd) of order n (n = 0 without filters). ZOH is exact for the measurement held
    over the step (scipy.signal.cont2discrete).
    """
    b, a = np.array([1.0]), np.array([1.0])
    if lowpass_T > 0:
        a = np.polymul(a, [lowpass_T, 1.0])
    if notch:
        b, a = np.polymul(b, num), np.polymul(a, den)
    if len(a) == 1:
        return np.zeros((0, 0)), np.zeros(0), np.zeros(0), float(b[0] / a[0])
    A, B, C, D = signal.tf2ss(b, a)
    Ad, Bd, Cd, Dd, _ = signal.cont2discrete((A, B, C, D), dt, method="zoh")
    return Ad, Bd[:, 0], Cd[0], float(Dd[0, 0])


def _sensors(cfg: Config, waves_on: bool) -> tuple[Sensors, np.ndarray]:
    sen = cfg.sensors
    Ad, Bd, Cd, Dd = filter_chain(sen.lowpass_T, sen.notch, sen.notch_num, sen.notch_den, cfg.sim.dt)
    std = np.array(sen.noise_std, float) * np.array([1.0, 1.0, np.pi / 180])
    wave_on = bool(sen.wave_motion and waves_on)
    sampled = bool(len(Bd) > 0 or np.any(std > 0) or wave_on)
    n = len(Bd)
    u0 = np.array(cfg.sim.eta0, float) * np.array([1.0, 1.0, np.pi / 180])
    # Filter states start at rest on the first measurement: x = (I - Ad)^-1 Bd u0.
    xf0 = np.zeros((3, n))
    if n:
        xf0 = np.linalg.solve(np.eye(n) - Ad, np.outer(Bd, u0)).T
    sens = Sensors(sampled, float(wave_on), std, np.repeat(Ad[None], 3, 0), np.repeat(Bd[None], 3, 0),
                   np.repeat(Cd[None], 3, 0), np.full(3, Dd))
    return sens, np.ascontiguousarray(xf0)


def controller_vector(ctl) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The law's parameters in the engine's layout (dpexp.loop.C_*, then the RBF data of
    :func:`rbf_vector`), centres (l, 6) and widths (l,)."""
    vec = np.zeros(22)
    vec[0] = LAWS[ctl.name]
    if isinstance(ctl, OpenLoopConfig):
        vec[19:22] = ctl.tau
        return np.concatenate([vec, rbf_vector(np.zeros((0, 6)), np.zeros(0))]), np.zeros((0, 6)), np.zeros(0)
    vec[1:4], vec[4:7], vec[7:10], vec[10:13] = ctl.K1, ctl.K2, ctl.Gamma, ctl.sigma
    if isinstance(ctl, ProposedConfig):
        vec[13:16] = ctl.dead_zone
        vec[16], vec[17], vec[18] = ctl.rho, ctl.gamma1, ctl.gamma2
    centers = rbf_centers(ctl.center_low, ctl.center_high, ctl.nodes)
    widths = np.full(ctl.nodes, float(ctl.width))
    return np.concatenate([vec, rbf_vector(centers, widths)]), centers, widths


def rbf_vector(centers: np.ndarray, widths: np.ndarray) -> np.ndarray:
    """The factorised-RBF data of dpexp.kernels.rbf (layout dpexp.kernels.R_*).

    Flag 1 when the centres are a per-dimension linspace kappa_j = low + j step and all widths are equal
    (the paper's layout, Hu et al. 2019, Sec. 4.1); then beta_j = C K_j q^j exactly (kernels.rbf).
    """
    n_l = len(widths)
    out = np.zeros(R_K - 22 + n_l)
    if n_l == 0:
        return out
    low = centers[0]
    step = (centers[-1] - low) / (n_l - 1) if n_l > 1 else np.zeros(6)
    lin = low + np.arange(n_l)[:, None] * step
    scale = max(float(np.abs(centers).max()), 1.0)
    fast = np.allclose(centers, lin, rtol=0.0, atol=1e-13 * scale) and np.all(widths == widths[0])
    ih2 = 1.0 / widths[0] ** 2
    logk = -np.sum(centers * centers, axis=1) * ih2
    out[0] = float(fast and np.abs(logk).max() < R_LIMIT)
    out[R_LOW - 22:R_LOW - 16], out[R_STEP - 22:R_STEP - 16] = low, step
    out[R_IH2 - 22], out[R_LKMAX - 22] = ih2, np.abs(logk).max()
    out[R_K - 22:] = np.exp(logk)
    return out


def _plant(cfg: Config, field, memory) -> Plant:
    ship, sea = cfg.ship, cfg.sea
    coef = BLENDERMANN[ship.wind.vessel_type]
    w = ship.wind
    beta = wind_velocity_towards(sea.wind.speed, sea.wind.direction, sea.wind.convention)
    wind = np.array([sea.wind.speed, beta, w.AF, w.AL, w.sL, w.Loa, coef.CDt, coef.CDl_bow, coef.CDl_stern,
                     coef.delta, np.cos(beta), np.sin(beta)])
    b = sea.bias
    std = np.array(b.std) * 1e3 if b.enabled else np.zeros(3)
    T = np.array(b.T, float)
    pp = np.concatenate([np.linalg.inv(np.array(ship.M, float)).ravel(), np.array(ship.D, float).ravel(),
                         current_velocity(sea.current.speed, sea.current.direction), wind, [RHO_AIR],
                         1.0 / T, noise_gain(std, T),
                         [float(ship.crossflow), ship.Lpp, ship.B, ship.T, ship.crossflow_cd]])
    assert pp.shape == (P_SIZE,)
    return Plant(pp, *_wave_arrays(field), *memory_arrays(memory))


def memory_arrays(memory) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The fluid-memory state-space fits of a dpexp.hydro.FluidMemory (or None) as flat arrays:
    mu_i = sum_j C_ij x_ij, x_ij_dot = A_ij x_ij + B_ij nu_r,j (Fossen 2021, sec. 6.x; MSS *ABC.mat)."""
    idx, A, B, C = [], [], [], []
    off = aoff = 0
    for (i, j), (Ar, Br, Cr) in sorted((memory.pairs if memory is not None else {}).items()):
        n = Ar.shape[0]
        idx.append([i, j, off, n, aoff])
        A.append(np.asarray(Ar, float).ravel())
        B.append(np.asarray(Br, float).ravel())
        C.append(np.asarray(Cr, float).ravel())
        off, aoff = off + n, aoff + n * n
    def cat(parts: list) -> np.ndarray:
        return np.ascontiguousarray(np.concatenate(parts)) if parts else np.zeros(0)

    return np.array(idx, dtype=np.int64).reshape(-1, 5), cat(A), cat(B), cat(C)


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
    """Per-component arrays and one (K, Nh, 9) table of Re H, Im H and drift."""
    if field is None:
        z = np.zeros(0)
        return z, z, z, z, z, z, z, z, np.zeros((0, 1, 9)), 1.0, False
    c = field.components
    n_h = len(field.headings)
    dh = 2.0 * np.pi / n_h
    if not np.allclose(field.headings, dh * np.arange(n_h)):
        raise ValueError("the wave field's heading grid must be uniform over [0, 2 pi) from 0")
    tab = np.concatenate([field.rao_re, field.rao_im, field.drift], axis=0)  # (9, K, Nh)
    arr = np.ascontiguousarray
    return (arr(c.omega), arr(c.direction), np.cos(c.direction), np.sin(c.direction), arr(c.amplitude),
            arr(c.phase), arr(c.wavenumber), np.mod(c.direction, 2.0 * np.pi) / dh,
            arr(np.transpose(tab, (1, 2, 0))), dh, bool(field.newman))


def build_problem(cfg: Config, field=None, wave_model: str = "none", memory=None) -> Problem:
    """The numeric problem of a validated config; ``field`` is the run's wave field (or None),
    ``memory`` its fluid-memory fit (a dpexp.hydro.FluidMemory, or None).

    State x = [eta, nu, b, theta (3 l), delta_hat, fluid-memory states].
    """
    sim = cfg.sim
    deg = np.array([1.0, 1.0, np.pi / 180])
    ctl, centers, widths = controller_vector(cfg.controller)
    n_l = len(widths)
    plant = _plant(cfg, field, memory)
    x0 = np.zeros(10 + 3 * n_l + len(plant.fm_B))
    x0[0:3] = np.array(sim.eta0) * deg
    x0[3:6] = np.array(sim.nu0) * deg
    if cfg.sea.bias.enabled:
        x0[6:9] = np.array(cfg.sea.bias.b0) * 1e3
    if not isinstance(cfg.controller, OpenLoopConfig):
        x0[9:9 + 3 * n_l] = cfg.controller.theta0
    if isinstance(cfg.controller, ProposedConfig):
        x0[9 + 3 * n_l] = cfg.controller.delta_hat0
    sens, xf0 = _sensors(cfg, field is not None)
    n_steps = int(round(sim.duration / sim.dt))
    return Problem(plant, sens, ctl, centers, widths, x0, xf0, np.array(sim.eta_d) * deg,
                   np.array(sim.settle_band) * deg, sim.dt, n_steps, int(round(sim.log_dt / sim.dt)),
                   sim.max_position, sim.max_velocity, sim.seed, field, wave_model)
