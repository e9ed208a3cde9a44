"""The slowly varying bias b: a first-order Markov process, earth-fixed, the bias model of the passive DP
observer (Fossen & Strand 1999, Automatica 35(1); Fossen 2021, ch. 13).

b_dot = -T_b^-1 b + E_b w with unit white noise w; E_b = std sqrt(2 / T_b) gives the stationary
standard deviation ``std``. b enters the body as R(psi)^T b.
"""

from __future__ import annotations

import numpy as np


def noise_gain(std: np.ndarray, T: np.ndarray) -> np.ndarray:
    """E_b such that the stationary standard deviation of b is ``std``: E_b^2 T_b / 2 = std^2."""
    return np.asarray(std, float) * np.sqrt(2.0 / np.asarray(T, float))


def bias_rhs(b: np.ndarray, w: np.ndarray, T: np.ndarray, E: np.ndarray) -> np.ndarray:
    """b_dot for the earth-fixed bias, given the white-noise sample ``w`` held over the step."""
    return -b / T + E * w
