"""Ocean current through the relative velocity (Fossen 2021, sec. 10.3)."""

from __future__ import annotations

import numpy as np

from dpexp.physics.vessel import rotation


def current_velocity(speed: float, direction_deg: float) -> np.ndarray:
    """Earth-fixed current velocity [north, east] (m/s); ``direction_deg`` is where it flows towards."""
    beta = np.deg2rad(direction_deg)
    return np.array([speed * np.cos(beta), speed * np.sin(beta)])


RHO_WATER = 1025.0  # kg/m^3, sea water (MSS crossFlowDrag.m)


def crossflow_drag(nu_r: np.ndarray, Lpp: float, B: float, T: float, cd: float, n: int = 20) -> np.ndarray:
    """Quadratic drag of the relative velocity: X = -0.5 rho (0.9 T B) |u_r| u_r and, by strip theory,
    Y = -int 0.5 rho T C_D |v_r + x r| (v_r + x r) dx, N = -int x (same) dx over the hull, x in
    [-L/2, L/2] (Fossen 2021, sec. 6.7; MSS crossFlowDrag.m; README physics). The integrals use ``n``
    strips at their midpoints (MSS sums n + 1 points). ``cd`` is Hoerner's 2-D cross-flow coefficient.
    """
    dx = Lpp / n
    xs = -Lpp / 2 + dx * (np.arange(n) + 0.5)
    ucf = nu_r[1] + xs * nu_r[2]
    f = -0.5 * RHO_WATER * T * cd * np.abs(ucf) * ucf * dx
    return np.array([-0.5 * RHO_WATER * 0.9 * T * B * abs(nu_r[0]) * nu_r[0], f.sum(), (xs * f).sum()])


def relative_velocity(nu: np.ndarray, psi: float, v_c: np.ndarray) -> np.ndarray:
    """nu_r = nu - [R(psi)^T v_c; 0] (Fossen 2021, sec. 10.3, irrotational current)."""
    v_body = rotation(psi)[:2, :2].T @ v_c
    return np.array([nu[0] - v_body[0], nu[1] - v_body[1], nu[2]])
