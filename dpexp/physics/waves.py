"""Irregular waves: the JONSWAP spectrum, spreading and the seeded MSS-style component draw.

Conventions (the same everywhere in dpexp):

* Earth axes x north, y east; directions are measured like the ship heading (0 = north, pi/2 = east).
* A wave component's ``direction`` Psi_k is the direction it *propagates towards*; the elevation is
  zeta = sum_k zeta_k cos(w_k t + phi_k - k_k (x cos Psi_k + y sin Psi_k)) (MSS ``Wave_init.m``).
* Relative wave heading beta_k = (Psi_k - psi) mod 2 pi in [0, 2 pi): 0 = following sea (waves travel
  towards the bow), pi = head sea, pi/2 = waves travelling towards starboard (coming from port).
  This is MSS's ``beta_wave - psi`` with "0 following sea, pi head sea" (MSS ``waveMotionRAO.m``;
  Fossen 2021, sec. 10.2) and the heading convention of the ShipX/WAMIT tables read by
  ``dpexp.physics.hydro``.

The per-run wave field (RAO and drift tables per component) and the wave-frequency motion and drift it
gives are in ``dpexp.physics.wave_field``; the built-in RAO/drift model for hulls without tables is
in ``dpexp.physics.wave_response``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

#: Acceleration of gravity, m/s^2: the value of MSS's ``Wave_init.m`` and ``wavespec.m``.
G = 9.81

Cutoff = Literal["mss", "corrected", "none"]


def dnv_gamma(hs: float, omega_p: float) -> float:
    """JONSWAP peak-enhancement factor from the DNV rule (DNV-RP-C205, sec. 3.5.5).

    k = 2 pi / (w_p sqrt(Hs)) = T_p / sqrt(Hs); k <= 3.6 -> 5; 3.6 < k <= 5 -> exp(5.75 - 1.15 k);
    k > 5 -> 1. Both sea states of Hu et al. (2019) give gamma = 1.
    """
    if hs <= 0.0:
        return 1.0
    k = 2.0 * np.pi / (omega_p * np.sqrt(hs))
    if k <= 3.6:
        return 5.0
    if k <= 5.0:
        return float(np.exp(5.75 - 1.15 * k))
    return 1.0


def _alpha_coef(alpha: str | float) -> float:
    if alpha == "mss":
        return 5.0 / 16.0
    if alpha == "paper":
        return 0.2
    if isinstance(alpha, str):
        raise ValueError(f"alpha must be 'mss', 'paper' or a float, not {alpha!r}")
    return float(alpha)


def jonswap(
    omega: ArrayLike, hs: float, omega_p: float, gamma: float | None = None, alpha: str | float = "mss"
) -> np.ndarray:
    """JONSWAP wave spectrum S(w) in m^2 s (DNV-RP-C205, sec. 3.5.5; Fossen 2021, sec. 10.2.1).

    S(w) = c alpha g^2 w^-5 exp(-1.25 (w_p/w)^4) gamma^r,  r = exp(-(w - w_p)^2 / (2 sigma^2 w_p^2)),
    sigma = 0.07 for w < w_p else 0.09, c = 1 - 0.287 ln(gamma), alpha = coef Hs^2 w_p^4 / g^2.

    Parameters
    ----------
    omega : array_like
        Wave frequencies, rad/s (>= 0; S(0) = 0 without warnings).
    hs, omega_p : float
        Significant wave height (m) and peak frequency (rad/s).
    gamma : float or None
        Peak enhancement; None uses :func:`dnv_gamma` (MSS's default rule).
    alpha : {"mss", "paper"} or float
        coef = 5/16 (today's MSS; m0 = Hs^2/16 for gamma = 1), 0.2 (the MSS of the paper's time,
        effective Hs 0.8 Hs), or the coefficient itself.
    """
    w = np.asarray(omega, dtype=float)
    g_ = dnv_gamma(hs, omega_p) if gamma is None else float(gamma)
    if g_ < 1.0:
        raise ValueError(f"gamma must be >= 1, got {g_}")
    a = _alpha_coef(alpha) * hs**2 * omega_p**4 / G**2
    c = 1.0 - 0.287 * np.log(g_)
    pos = w > 0.0
    wp = np.where(pos, w, 1.0)
    sigma = np.where(wp < omega_p, 0.07, 0.09)
    r = np.exp(-((wp - omega_p) ** 2) / (2.0 * sigma**2 * omega_p**2))
    s = c * a * G**2 * wp**-5 * np.exp(-1.25 * (omega_p / wp) ** 4) * g_**r
    return np.where(pos, s, 0.0)


def spreading(dpsi: ArrayLike, s: int = 2) -> np.ndarray:
    """cos^(2s) directional spreading, normalised to integral 1 over |dpsi| <= pi/2, zero outside.

    K(s) cos^(2s)(dpsi), K = 2^(2s-1) s! (s-1)! / (pi (2s-1)!) (MSS ``Wave_init.m``; Fossen 2021,
    sec. 10.2.1). ``dpsi`` is the angle from the mean direction, rad.
    """
    from math import factorial

    s = int(s)
    if s < 1:
        raise ValueError("spreading exponent s must be >= 1")
    d = np.asarray(dpsi, dtype=float)
    d = (d + np.pi) % (2.0 * np.pi) - np.pi
    k = 2.0 ** (2 * s - 1) * factorial(s) * factorial(s - 1) / (np.pi * factorial(2 * s - 1))
    return np.where(np.abs(d) <= np.pi / 2, k * np.cos(d) ** (2 * s), 0.0)


@dataclass(frozen=True)
class WaveComponents:
    """Harmonic wave components, all arrays (K,).

    Attributes
    ----------
    omega : rad/s.  direction : rad, propagation direction Psi_k in earth axes (0 north, pi/2 east),
    wrapped to [-pi, pi).  amplitude : m.  phase : rad.  wavenumber : rad/m (deep water k = w^2/g).
    """

    omega: np.ndarray
    direction: np.ndarray
    amplitude: np.ndarray
    phase: np.ndarray
    wavenumber: np.ndarray

    def __len__(self) -> int:
        return int(self.omega.size)


def _cell_threshold(cutoff: str, hs: float, energy_limit: float, n_cells: int) -> float:
    """The energy a cell needs to be kept (N = ``n_cells``, the grid cells):

    * ``"mss"``: energy_limit * (4 Hs)^2 / N. This is MSS's test E / mean_energy >= limit with
      mean_energy = (4 Hs)^2 / N: the sea's m0 is (Hs/4)^2, so the threshold is 256 times too high.
    * ``"corrected"``: energy_limit * (Hs/4)^2 / N (limit relative to the true mean cell energy).
    * ``"none"``: every cell is kept.
    """
    if cutoff == "none":
        return -np.inf
    if cutoff == "mss":
        return energy_limit * (4.0 * hs) ** 2 / n_cells
    if cutoff == "corrected":
        return energy_limit * (hs / 4.0) ** 2 / n_cells
    raise ValueError(f"cutoff must be 'mss', 'corrected' or 'none', not {cutoff!r}")


def _direction_cells(spread: bool, n_dir: int, spreading_s: int) -> tuple[float, np.ndarray, np.ndarray]:
    """The direction cells of MSS's ``Wave_init.m``: width dpsi, centres relative to the mean direction,
    and s(psi) dpsi; one cell (the mean, s dpsi = 1) for a sea without spreading."""
    if not spread:
        return np.pi, np.zeros(1), np.ones(1)
    dpsi = np.pi / n_dir
    rel = -np.pi / 2 + dpsi * (np.arange(n_dir) + 0.5)
    return dpsi, rel, spreading(rel, spreading_s) * dpsi


def draw_components(hs: float, omega_p: float, mean_direction: float, rng: np.random.Generator,
                    n_freq: int = 20, n_dir: int = 10, spreading_s: int = 2, spread: bool = True,
                    alpha: str | float = "mss", gamma: float | None = None, cutoff: Cutoff = "corrected",
                    energy_limit: float = 0.005) -> WaveComponents:
    """Draw wave components the way MSS's ``Wave_init.m`` does (README physics).

    Grid: w_m = m dw (m = 1..n_freq), dw = 3 w_p / n_freq; n_dir direction cells of width
    dpsi = pi / n_dir centred over mean +- 90 deg (one direction, the mean, if ``spread`` is False,
    with s(psi) dpsi = 1). Cell energy E = S(w_m) s(psi_n) dw dpsi with S and s at the cell's grid
    frequency and centre direction; amplitude zeta = sqrt(2 E). Random numbers, drawn for every cell
    (frequency outer, direction inner) before the cut-off, in MSS's order: phases U(0, 2 pi), direction
    offsets dpsi (U - 1/2) (spread sea only), frequency offsets dw (U - 1/2).

    Cut-off: a cell is kept if E >= the threshold of :func:`_cell_threshold` (``cutoff``).

    Parameters
    ----------
    hs, omega_p, mean_direction : float
        Significant wave height (m), peak frequency (rad/s), mean propagation direction (rad, earth).
    rng : numpy.random.Generator
        The only source of randomness: same generator state -> identical draw.
    """
    if hs <= 0.0:
        e = np.zeros(0)
        return WaveComponents(e, e.copy(), e.copy(), e.copy(), e.copy())
    dw = 3.0 * omega_p / n_freq
    w_grid = dw * np.arange(1, n_freq + 1)
    dpsi, rel, spr = _direction_cells(spread, n_dir, spreading_s)
    n_cells = w_grid.size * rel.size
    phase = rng.random(n_cells) * 2.0 * np.pi
    d_off = dpsi * (rng.random(n_cells) - 0.5) * float(spread)
    w_off = dw * (rng.random(n_cells) - 0.5)
    energy = (jonswap(w_grid, hs, omega_p, gamma, alpha)[:, None] * dw * spr[None, :]).ravel()
    keep = energy >= _cell_threshold(cutoff, hs, energy_limit, n_cells)
    omega = (np.repeat(w_grid, rel.size) + w_off)[keep]
    direction = np.tile(mean_direction + rel, w_grid.size) + d_off
    direction = (direction[keep] + np.pi) % (2.0 * np.pi) - np.pi
    return WaveComponents(
        omega=omega,
        direction=direction,
        amplitude=np.sqrt(2.0 * energy[keep]),
        phase=phase[keep],
        wavenumber=omega**2 / G,
    )


def phases(c: WaveComponents, t: ArrayLike, x: float, y: float) -> np.ndarray:
    """Component phase angles w_k t + phi_k - k_k (x cos Psi_k + y sin Psi_k); shape t.shape + (K,)."""
    t = np.asarray(t, dtype=float)[..., None]
    return c.omega * t + c.phase - c.wavenumber * (x * np.cos(c.direction) + y * np.sin(c.direction))


def elevation(components: WaveComponents, t: ArrayLike, x: float = 0.0, y: float = 0.0) -> np.ndarray:
    """Wave elevation zeta(t, x, y) = sum_k zeta_k cos(theta_k), m (MSS ``Wave_init.m``; Fossen 2021,
    sec. 10.2). ``t`` may be an array; the result has its shape."""
    return np.cos(phases(components, t, x, y)) @ components.amplitude
