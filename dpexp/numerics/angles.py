"""Angle helpers for compiled kernels."""

from __future__ import annotations

import numpy as np
from numba import njit

TWO_PI = 2.0 * np.pi


@njit(cache=True, inline="always")
def wrap(e):
    """e wrapped to [-pi, pi) as dpexp.physics.vessel.wrap; an angle already inside is returned as it is (the
    modulo, a libm call, only runs outside; inside, the result differs from (e + pi) % 2 pi - pi by at
    most one rounding of e + pi, below 4.5e-16 rad)."""
    if -np.pi <= e < np.pi:
        return e
    return (e + np.pi) % TWO_PI - np.pi
