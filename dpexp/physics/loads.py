"""Compiled (numba) environmental loads of the closed loop: bias, wave drift, wind, current and
cross-flow drag, summed into the disturbance d in the body frame; the per-step wave terms are in
:mod:`dpexp.physics.kernels_waves`. Scalar code on preallocated arrays; the numpy originals they must
agree with are :mod:`dpexp.physics.wind`, :mod:`dpexp.physics.current` and :mod:`dpexp.physics.bias`.
"""

from __future__ import annotations

import sys

import numpy as np
from numba import njit

from dpexp.numerics import layout
from dpexp.numerics.jitcache import key_caches
from dpexp.numerics.layout import PLANT, SCRATCH, STATE

# Offsets in the plant vector ``pp`` (dpexp.numerics.layout.PLANT).
P_D, P_VC, P_RHO = PLANT.offsets("D", "v_c", "rho_air")
P_WIND_SPEED, P_WIND_COS, P_WIND_SIN = PLANT.offsets("wind_speed", "wind_cos", "wind_sin")
P_AF, P_AL, P_SL, P_LOA, P_WIND_DELTA = PLANT.offsets("AF", "AL", "sL", "Loa", "wind_delta")
P_CDT, P_CDL_BOW, P_CDL_STERN = PLANT.offsets("CDt", "CDl_bow", "CDl_stern")
P_XF, P_XF_L, P_XF_B, P_XF_T, P_XF_CD = PLANT.offsets("crossflow", "Lpp", "B", "T", "crossflow_cd")
XF_STRIPS = 20  # strips of the cross-flow integral (MSS crossFlowDrag.m uses 20)
RHO_WATER = 1025.0  # kg/m^3 (MSS crossFlowDrag.m)
# Offsets in the scratch vector ``w`` (dpexp.numerics.layout.SCRATCH) and the state x (STATE).
W_D, W_BIAS, W_DRIFT, W_WIND, W_CUR, W_XFLOW = SCRATCH.offsets("d", "bias", "drift", "wind", "current",
                                                               "crossflow")
W_NUC = SCRATCH.offset("nu_c")
X_NU, X_B = STATE.offsets("nu", "b")


@njit(cache=True, inline="always")
def _wind(pp, x, c, s, w):
    """Blendermann (1994) wind load into w[W_WIND:], as dpexp.physics.wind.wind_force; c, s = cos,
    sin psi.

    cos(beta_w - psi) and sin(beta_w - psi) come from the stored cos, sin beta_w; cos g and sin |g| from
    the relative wind itself, so one atan2 is the only transcendental call.
    """
    o = W_WIND
    w[o] = w[o + 1] = w[o + 2] = 0.0
    speed = pp[P_WIND_SPEED]
    if speed == 0.0:
        return
    cb, sb = pp[P_WIND_COS], pp[P_WIND_SIN]
    u_rw = x[X_NU] - speed * (cb * c + sb * s)
    v_rw = x[X_NU + 1] - speed * (sb * c - cb * s)
    v2 = u_rw * u_rw + v_rw * v_rw
    if v2 == 0.0:
        return
    vr = np.sqrt(v2)
    cg, sg = u_rw / vr, abs(v_rw) / vr  # cos g, sin |g| with g = -atan2(v_rw, u_rw)
    g = np.arctan2(abs(v_rw), u_rw)
    AF, AL, sL, Loa, CDt, delta = pp[P_AF], pp[P_AL], pp[P_SL], pp[P_LOA], pp[P_CDT], pp[P_WIND_DELTA]
    cdl_af = pp[P_CDL_BOW] if cg >= 0.0 else pp[P_CDL_STERN]
    cdl = cdl_af * AF / AL
    s2 = 2.0 * sg * cg
    den = 1.0 - 0.5 * delta * (1.0 - cdl / CDt) * s2 * s2
    sign = -1.0 if v_rw > 0.0 else 1.0
    cy = sign * CDt * sg / den
    q = 0.5 * pp[P_RHO] * v2
    w[o] = q * (-cdl_af * cg / den) * AF
    w[o + 1] = q * cy * AL
    w[o + 2] = q * (sL / Loa - 0.18 * (g - 0.5 * np.pi)) * cy * AL * Loa


@njit(cache=True, inline="always")
def _crossflow(pp, u_r, v_r, r, w):
    """Cross-flow drag of nu_r into w[W_XFLOW:], as dpexp.physics.current.crossflow_drag."""
    o = W_XFLOW
    w[o] = w[o + 1] = w[o + 2] = 0.0
    if pp[P_XF] == 0.0:
        return
    L, T, cd = pp[P_XF_L], pp[P_XF_T], pp[P_XF_CD]
    dx = L / XF_STRIPS
    k = -0.5 * RHO_WATER * T * cd * dx
    y = n = 0.0
    for i in range(XF_STRIPS):
        xs = -0.5 * L + dx * (i + 0.5)
        ucf = v_r + xs * r
        f = k * abs(ucf) * ucf
        y += f
        n += xs * f
    w[o] = -0.5 * RHO_WATER * 0.9 * T * pp[P_XF_B] * abs(u_r) * u_r
    w[o + 1] = y
    w[o + 2] = n


@njit(cache=True, inline="always")
def environment_loads(pp, x, c, s, drift, w):
    """d = R^T b + drift + wind + D (nu - nu_r) + cross-flow drag(nu_r), body frame, to w[W_D:]; its
    parts to w[W_BIAS:], w[W_DRIFT:], w[W_WIND:], w[W_CUR:], w[W_XFLOW:], and the current's body-frame
    velocity nu - nu_r to w[W_NUC:] (for the extra loads); c, s = cos, sin psi."""
    w[W_BIAS] = c * x[X_B] + s * x[X_B + 1]
    w[W_BIAS + 1] = -s * x[X_B] + c * x[X_B + 1]
    w[W_BIAS + 2] = x[X_B + 2]
    for i in range(3):
        w[W_DRIFT + i] = drift[i]
    _wind(pp, x, c, s, w)
    vb0 = c * pp[P_VC] + s * pp[P_VC + 1]
    vb1 = -s * pp[P_VC] + c * pp[P_VC + 1]
    w[W_NUC], w[W_NUC + 1], w[W_NUC + 2] = vb0, vb1, 0.0
    for i in range(3):
        w[W_CUR + i] = pp[P_D + 3 * i] * vb0 + pp[P_D + 3 * i + 1] * vb1
    _crossflow(pp, x[X_NU] - vb0, x[X_NU + 1] - vb1, x[X_NU + 2], w)
    for i in range(3):
        w[W_D + i] = w[W_BIAS + i] + w[W_DRIFT + i] + w[W_WIND + i] + w[W_CUR + i] + w[W_XFLOW + i]


# Offsets above come from dpexp.numerics.layout: the numba cache of every function here is keyed on both
# sources.
CACHE_KEYED = key_caches(sys.modules[__name__], (sys.modules[__name__], layout))
