"""Wind loads from the coefficient set of Blendermann (1994).

References
----------
W. Blendermann (1994), "Parameter identification of wind loads on ships", J. Wind Eng. Ind. Aerodyn. 51,
339-351. T. I. Fossen (2021), *Handbook of Marine Craft Hydrodynamics and Motion Control*, 2nd ed., sec. 10.1.
The coefficient table is Fossen (2021), Table 10.2 (as also used by MSS ``blendermann94.m``).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

RHO_AIR = 1.224  # kg/m^3, air at 20 C (Fossen 2021, sec. 10.1)


class Blendermann(NamedTuple):
    """One row of Blendermann's table: CD_t, CD_l,AF(0), CD_l,AF(pi), delta."""

    CDt: float
    CDl_bow: float
    CDl_stern: float
    delta: float


# Fossen (2021), Table 10.2 (Blendermann 1994); the drilling-vessel ranges are taken at their midpoints.
BLENDERMANN: dict[str, Blendermann] = {
    "car_carrier": Blendermann(0.95, 0.55, 0.60, 0.80),
    "cargo_loaded": Blendermann(0.85, 0.65, 0.55, 0.40),
    "cargo_container_on_deck": Blendermann(0.85, 0.55, 0.50, 0.40),
    "container_loaded": Blendermann(0.90, 0.55, 0.55, 0.40),
    "destroyer": Blendermann(0.85, 0.60, 0.65, 0.65),
    "diving_support": Blendermann(0.90, 0.60, 0.80, 0.55),
    "drilling": Blendermann(1.00, 0.85, 0.925, 0.10),
    "ferry": Blendermann(0.90, 0.45, 0.50, 0.80),
    "fishing": Blendermann(0.95, 0.70, 0.70, 0.40),
    "lng_tanker": Blendermann(0.70, 0.60, 0.65, 0.50),
    "offshore_supply": Blendermann(0.90, 0.55, 0.80, 0.55),
    "passenger_liner": Blendermann(0.90, 0.40, 0.40, 0.80),
    "research": Blendermann(0.85, 0.55, 0.65, 0.60),
    "speed_boat": Blendermann(0.90, 0.55, 0.60, 0.60),
    "tanker_loaded": Blendermann(0.70, 0.90, 0.55, 0.40),
    "tanker_ballast": Blendermann(0.70, 0.75, 0.55, 0.40),
    "tender": Blendermann(0.85, 0.55, 0.55, 0.65),
}


def wind_velocity_towards(speed: float, direction_deg: float, convention: str) -> float:
    """Direction the wind blows towards (rad) from a config's direction and convention."""
    beta = np.deg2rad(direction_deg)
    return float(beta if convention == "towards" else beta + np.pi)


def wind_coefficients(gamma: float, coef: Blendermann, AF: float, AL: float, sL: float, Loa: float):
    """Blendermann's CX, CY, CN at the angle of attack ``gamma`` (rad, 0 = wind on the bow).

    CX = -CD_l,AF cos(g)/den, CY = CD_t sin(g)/den, CN = (sL/Loa - 0.18 (g - pi/2)) CY,
    den = 1 - delta/2 (1 - CD_l/CD_t) sin^2(2 g), CD_l = CD_l,AF AF/AL (Fossen 2021, eqs. 10.9-10.12).
    The formulas hold for g in [0, pi]; port winds use the hull's symmetry (CY, CN odd in g), which
    MSS ``blendermann94.m`` does not apply to CN.
    """
    g = abs(gamma)
    cdl_af = coef.CDl_bow if g <= np.pi / 2 else coef.CDl_stern
    cdl = cdl_af * AF / AL
    den = 1.0 - 0.5 * coef.delta * (1.0 - cdl / coef.CDt) * np.sin(2.0 * g) ** 2
    cx = -cdl_af * np.cos(g) / den
    cy = coef.CDt * np.sin(g) / den
    cn = (sL / Loa - 0.18 * (g - np.pi / 2)) * cy
    sign = 1.0 if gamma >= 0 else -1.0
    return cx, sign * cy, sign * cn


def wind_force(nu: np.ndarray, psi: float, speed: float, beta_towards: float, coef: Blendermann,
               AF: float, AL: float, sL: float, Loa: float) -> np.ndarray:
    """Body-frame wind force and moment [X, Y, N] (N, N, N m) on a ship moving with ``nu``.

    Relative wind u_rw = u - V_w cos(beta_w - psi), v_rw = v - V_w sin(beta_w - psi) with beta_w the
    direction the wind blows towards; angle of attack gamma = -atan2(v_rw, u_rw); force
    0.5 rho_a V_rw^2 [CX AF, CY AL, CN AL Loa] (Fossen 2021, eqs. 10.5-10.8). Without wind (V_w = 0)
    the load is zero: the air drag of the ship's own slow motion is left out, so ``sea=calm`` has d = 0.
    """
    if speed == 0.0:
        return np.zeros(3)
    u_rw = nu[0] - speed * np.cos(beta_towards - psi)
    v_rw = nu[1] - speed * np.sin(beta_towards - psi)
    v2 = u_rw * u_rw + v_rw * v_rw
    if v2 == 0.0:
        return np.zeros(3)
    cx, cy, cn = wind_coefficients(-np.arctan2(v_rw, u_rw), coef, AF, AL, sL, Loa)
    q = 0.5 * RHO_AIR * v2
    return np.array([q * cx * AF, q * cy * AL, q * cn * AL * Loa])
