"""The low-frequency 3-DOF ship model: kinematics and a pure right-hand side.

eta = [x, y, psi] (north, east, heading; earth-fixed), nu = [u, v, r] (body).
eta_dot = J(psi) nu, M nu_dot = tau + d - D nu (Hu et al. 2019, eqs. 1-2; the linear low-speed DP model of
Fossen, Sagatun & Sorensen 1996 and MSS supply.m),
where d collects every environmental load in the body frame (bias, drift, wind and the current's
effect D (nu - nu_r)), so that D nu_r appears as in Fossen (2021), sec. 10.3.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def wrap(angle: float | np.ndarray) -> float | np.ndarray:
    """Wrap an angle (rad) to [-pi, pi)."""
    return (np.asarray(angle) + np.pi) % (2.0 * np.pi) - np.pi


def rotation(psi: float) -> np.ndarray:
    """J(psi) = R_z(psi), the 3-DOF rotation body -> earth (Hu et al. 2019, eq. 1)."""
    c, s = np.cos(psi), np.sin(psi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rotation_T_dpsi(psi: float) -> np.ndarray:
    """d J(psi)^T / d psi, used by alpha1_dot (Hu et al. 2019, eq. 14)."""
    c, s = np.cos(psi), np.sin(psi)
    return np.array([[-s, c, 0.0], [-c, -s, 0.0], [0.0, 0.0, 0.0]])


@dataclass(frozen=True)
class Vessel:
    """Mass and damping of the low-frequency model (SI: kg, kg m, kg m^2; N s/m, N s, N m s)."""

    M: np.ndarray
    D: np.ndarray


def vessel_rhs(t: float, x: np.ndarray, u: np.ndarray, params: Vessel) -> np.ndarray:
    """x_dot of the low-frequency model, x = [eta, nu], u = tau + d (body frame).

    Parameters
    ----------
    t : float
        Time (s); the model is time invariant.
    x : ndarray, shape (6,)
        [x, y, psi, u, v, r].
    u : ndarray, shape (3,)
        Total body-frame force and moment tau + d (N, N, N m).
    params : Vessel
        M and D.
    """
    eta, nu = np.split(np.asarray(x, dtype=float), 2)
    eta_dot = rotation(eta[2]) @ nu
    nu_dot = np.linalg.solve(params.M, u - params.D @ nu)
    return np.concatenate([eta_dot, nu_dot])
