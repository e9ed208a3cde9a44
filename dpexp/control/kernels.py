"""Compiled (numba) building blocks of the closed loop: the control laws (with the RBF network) and the
environmental loads; the per-step wave terms are in :mod:`dpexp.physics.kernels_waves`. Scalar code on
preallocated arrays; the numpy originals they must agree with are in :mod:`dpexp.control.proposed`,
:mod:`dpexp.physics` and :mod:`dpexp.physics.waves`.
"""

from __future__ import annotations

import sys

import numpy as np
from numba import njit

from dpexp.numerics import layout
from dpexp.numerics.jitcache import key_caches
from dpexp.numerics.layout import CONTROL, PLANT, SCRATCH, STATE

LAW_OPEN, LAW_PROPOSED, LAW_BASELINE = 0, 1, 2
TWO_PI = 2.0 * np.pi
# Offsets in the plant vector ``pp`` (dpexp.numerics.layout.PLANT).
P_D, P_VC, P_RHO = PLANT.offsets("D", "v_c", "rho_air")
P_WIND_SPEED, P_WIND_COS, P_WIND_SIN = PLANT.offsets("wind_speed", "wind_cos", "wind_sin")
P_AF, P_AL, P_SL, P_LOA, P_WIND_DELTA = PLANT.offsets("AF", "AL", "sL", "Loa", "wind_delta")
P_CDT, P_CDL_BOW, P_CDL_STERN = PLANT.offsets("CDt", "CDl_bow", "CDl_stern")
P_XF, P_XF_L, P_XF_B, P_XF_T, P_XF_CD = PLANT.offsets("crossflow", "Lpp", "B", "T", "crossflow_cd")
XF_STRIPS = 20
RHO_WATER = 1025.0  # kg/m^3 (MSS crossFlowDrag.m)
# Offsets in the scratch vector ``w`` (dpexp.numerics.layout.SCRATCH; beta_j from W_BETA).
W_TAU, W_A1D, W_D = SCRATCH.offsets("tau", "alpha1_dot", "d")
W_BIAS, W_DRIFT, W_WIND, W_CUR, W_XFLOW = SCRATCH.offsets("bias", "drift", "wind", "current", "crossflow")
W_BETA = SCRATCH.offset("beta")
# Offsets in the controller vector ``ctl`` (dpexp.numerics.layout.CONTROL; K_j from R_K).
C_LAW, C_K1, C_K2, C_GAM, C_SIG = CONTROL.offsets("law", "K1", "K2", "Gamma", "sigma")
C_DZ, C_RHO, C_G1, C_G2, C_TAU = CONTROL.offsets("dead_zone", "rho", "gamma1", "gamma2", "tau")
R_FAST, R_LOW, R_STEP = CONTROL.offsets("rbf_fast", "rbf_low", "rbf_step")
R_IH2, R_LKMAX, R_K = CONTROL.offsets("rbf_ih2", "rbf_lkmax", "rbf_K")
# Offsets in the state x (dpexp.numerics.layout.STATE; theta (THETA_ROWS, l) row-major from X_THETA).
X_NU, X_B, X_DELTA, X_THETA = STATE.offsets("nu", "b", "delta_hat", "theta")
# Beyond this the factorised exponentials could overflow or underflow: the generic path is used.
RBF_LIMIT = 600.0


@njit(cache=True, inline="always")
def wrap(e):
    """e wrapped to [-pi, pi) as dpexp.physics.vessel.wrap; an angle already inside is returned as it is (the
    modulo, a libm call, only runs outside; inside, the result differs from (e + pi) % 2 pi - pi by at
    most one rounding of e + pi, below 4.5e-16 rad)."""
    if -np.pi <= e < np.pi:
        return e
    return (e + np.pi) % TWO_PI - np.pi


@njit(cache=True, inline="always")
def rbf(ctl, centers, iw2, s0, s1, s2, s3, s4, s5, w):
    """beta_j = exp(-|s - kappa_j|^2 / h_j^2) into w[W_BETA:] (Hu et al. 2019, eq. 6).

    With centres kappa_j = low + j step and one width h (the paper's layout, Sec. 4.1) it is
    factorised exactly: beta_j = C K_j q^j, C = exp((2 s.low - |s|^2) / h^2), q = exp(2 s.step / h^2),
    K_j = exp(-|kappa_j|^2 / h^2): two exponentials instead of l. The generic sum is used for any
    other layout and whenever a factor could leave the range of doubles (RBF_LIMIT).
    """
    n_l = iw2.shape[0]
    if ctl[R_FAST] != 0.0:
        ih2 = ctl[R_IH2]
        ss = s0 * s0 + s1 * s1 + s2 * s2 + s3 * s3 + s4 * s4 + s5 * s5
        sl = (s0 * ctl[R_LOW] + s1 * ctl[R_LOW + 1] + s2 * ctl[R_LOW + 2] + s3 * ctl[R_LOW + 3]
              + s4 * ctl[R_LOW + 4] + s5 * ctl[R_LOW + 5])
        sd = (s0 * ctl[R_STEP] + s1 * ctl[R_STEP + 1] + s2 * ctl[R_STEP + 2] + s3 * ctl[R_STEP + 3]
              + s4 * ctl[R_STEP + 4] + s5 * ctl[R_STEP + 5])
        lc, lq = (2.0 * sl - ss) * ih2, 2.0 * sd * ih2
        if abs(lc) + (n_l - 1) * abs(lq) + ctl[R_LKMAX] < RBF_LIMIT:
            _geometric(np.exp(lc), np.exp(lq), ctl, w, n_l)
            return
    for j in range(n_l):
        d0, d1, d2 = s0 - centers[j, 0], s1 - centers[j, 1], s2 - centers[j, 2]
        d3, d4, d5 = s3 - centers[j, 3], s4 - centers[j, 4], s5 - centers[j, 5]
        w[W_BETA + j] = np.exp(-(d0 * d0 + d1 * d1 + d2 * d2 + d3 * d3 + d4 * d4 + d5 * d5) * iw2[j])


@njit(cache=True, inline="always")
def _geometric(p, q, ctl, w, n_l):
    """w[W_BETA + j] = K_j p q^j, j < n_l, by four interleaved products (short dependency chains)."""
    q2 = q * q
    q4 = q2 * q2
    p0, p1, p2, p3 = p, p * q, p * q2, p * q2 * q
    j = 0
    while j + 4 <= n_l:
        w[W_BETA + j] = p0 * ctl[R_K + j]
        w[W_BETA + j + 1] = p1 * ctl[R_K + j + 1]
        w[W_BETA + j + 2] = p2 * ctl[R_K + j + 2]
        w[W_BETA + j + 3] = p3 * ctl[R_K + j + 3]
        p0, p1, p2, p3 = p0 * q4, p1 * q4, p2 * q4, p3 * q4
        j += 4
    for m in range(n_l - j):
        w[W_BETA + j + m] = (p0, p1, p2)[m] * ctl[R_K + j + m]


@njit(cache=True, inline="always")
def _weights(x, dx, w, o, n_l, frozen, gamma, sigma, z2):
    """theta_i^T beta for the row theta_i = x[o:o+l], and theta_i_dot into dx[o:o+l]:
    -Gamma_i (beta z2_i + sigma_i theta_i), or 0 inside the dead zone (``frozen``, eq. 26)."""
    m = 0.0 if frozen else -gamma
    acc = 0.0
    for j in range(n_l):
        bj = w[W_BETA + j]
        th = x[o + j]
        acc += th * bj
        dx[o + j] = m * (bj * z2 + sigma * th)
    return acc


@njit(cache=True, inline="always")
def law(ctl, centers, iw2, eta, c, s, x, dx, eta_d, w):
    """tau (to w[W_TAU:]) and the law's state derivatives (to ``dx``) at the closed-loop state ``x``.

    Hu et al. (2019): z1, z2 (eqs. 10-13), alpha1 (eq. 15), alpha1_dot analytic (eq. 14), the Gaussian
    RBF network (eq. 6), tau (eq. 23), h_r (eq. 24), delta_hat_dot (eq. 25), theta_dot with dead zone
    (eq. 26); the baseline (eqs. 36-37) drops the dead zone and h_r. ``eta`` is the position the law
    sees, c, s = cos, sin of eta[2]; x, ``ctl``: layouts dpexp.numerics.layout.STATE, CONTROL (X_*, C_*);
    ``iw2`` = 1/h_j^2; alpha1_dot goes to w[W_A1D:], beta to w[W_BETA:].
    """
    kind = int(ctl[C_LAW])
    if kind == LAW_OPEN:
        for i in range(3):
            w[W_TAU + i] = ctl[C_TAU + i]
            w[W_A1D + i] = 0.0
        return
    n_l = iw2.shape[0]
    u, v, r = x[X_NU], x[X_NU + 1], x[X_NU + 2]
    z1x, z1y = eta[0] - eta_d[0], eta[1] - eta_d[1]
    z1r = wrap(eta[2] - eta_d[2])
    k1x, k1y, k1r = ctl[C_K1] * z1x, ctl[C_K1 + 1] * z1y, ctl[C_K1 + 2] * z1r
    p = ctl[C_K1] * (c * u - s * v)
    q = ctl[C_K1 + 1] * (s * u + c * v)
    a0 = -(-s * k1x + c * k1y) * r - (c * p + s * q)
    a1 = -(-c * k1x - s * k1y) * r - (-s * p + c * q)
    a2 = -ctl[C_K1 + 2] * r
    w[W_A1D], w[W_A1D + 1], w[W_A1D + 2] = a0, a1, a2
    z2x = u + (c * k1x + s * k1y)
    z2y = v + (-s * k1x + c * k1y)
    z2r = r + k1r
    t0 = -(c * z1x + s * z1y) - ctl[C_K2] * z2x
    t1 = -(-s * z1x + c * z1y) - ctl[C_K2 + 1] * z2y
    t2 = -z1r - ctl[C_K2 + 2] * z2r
    rbf(ctl, centers, iw2, u, v, r, a0, a1, a2, w)
    robust = kind == LAW_PROPOSED
    o0 = _weights(x, dx, w, X_THETA, n_l, robust and abs(z2x) < ctl[C_DZ], ctl[C_GAM], ctl[C_SIG], z2x)
    o1 = _weights(x, dx, w, X_THETA + n_l, n_l, robust and abs(z2y) < ctl[C_DZ + 1], ctl[C_GAM + 1],
                  ctl[C_SIG + 1], z2y)
    o2 = _weights(x, dx, w, X_THETA + 2 * n_l, n_l, robust and abs(z2r) < ctl[C_DZ + 2], ctl[C_GAM + 2],
                  ctl[C_SIG + 2], z2r)
    w[W_TAU], w[W_TAU + 1], w[W_TAU + 2] = t0 + o0, t1 + o1, t2 + o2
    if not robust:
        dx[X_DELTA] = 0.0
        return
    delta = x[X_DELTA]
    nz2 = np.sqrt(z2x * z2x + z2y * z2y + z2r * z2r)
    gain = delta * delta / (delta * nz2 + ctl[C_RHO])
    w[W_TAU] -= z2x * gain
    w[W_TAU + 1] -= z2y * gain
    w[W_TAU + 2] -= z2r * gain
    dx[X_DELTA] = ctl[C_G1] * (nz2 - ctl[C_G2] * delta)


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
    parts to w[W_BIAS:], w[W_DRIFT:], w[W_WIND:], w[W_CUR:], w[W_XFLOW:]; c, s = cos, sin psi."""
    w[W_BIAS] = c * x[X_B] + s * x[X_B + 1]
    w[W_BIAS + 1] = -s * x[X_B] + c * x[X_B + 1]
    w[W_BIAS + 2] = x[X_B + 2]
    for i in range(3):
        w[W_DRIFT + i] = drift[i]
    _wind(pp, x, c, s, w)
    vb0 = c * pp[P_VC] + s * pp[P_VC + 1]
    vb1 = -s * pp[P_VC] + c * pp[P_VC + 1]
    for i in range(3):
        w[W_CUR + i] = pp[P_D + 3 * i] * vb0 + pp[P_D + 3 * i + 1] * vb1
    _crossflow(pp, x[X_NU] - vb0, x[X_NU + 1] - vb1, x[X_NU + 2], w)
    for i in range(3):
        w[W_D + i] = w[W_BIAS + i] + w[W_DRIFT + i] + w[W_WIND + i] + w[W_CUR + i] + w[W_XFLOW + i]


# Offsets above come from dpexp.numerics.layout: the numba cache of every function here is keyed on both
# sources.
CACHE_KEYED = key_caches(sys.modules[__name__], (sys.modules[__name__], layout))
