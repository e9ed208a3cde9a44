"""Compiled (numba) building blocks of the closed loop: the control laws (with the RBF network) and the
environmental loads; the per-step wave terms are in :mod:`dpexp.kernels_waves`. Scalar code on
preallocated arrays; the numpy originals they must agree with are in :mod:`dpexp.control.proposed`,
:mod:`dpexp.environment` and :mod:`dpexp.environment.waves`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

LAW_OPEN, LAW_PROPOSED, LAW_BASELINE = 0, 1, 2
TWO_PI = 2.0 * np.pi
# Layout of the flat plant vector ``pp`` (dpexp.problem.plant_vector): M^-1 and D row-major, the
# earth-fixed current, the wind [V, beta, AF, AL, sL, Loa, CDt, CDl_bow, CDl_stern, delta, cos b, sin b],
# the air density, the bias's 1/T_b and E_b. Kernels take this one array rather than a tuple of arrays:
# a call that passes a tuple copies and reference-counts every member.
P_MINV, P_D, P_VC, P_WIND, P_RHO, P_TINV, P_E = 0, 9, 18, 20, 32, 33, 36
# Cross-flow drag: on (1) / off (0), then Lpp, B, T, Hoerner's C_D (dpexp.environment.current).
P_XF, P_XF_L, P_XF_B, P_XF_T, P_XF_CD, P_SIZE = 39, 40, 41, 42, 43, 44
XF_STRIPS = 20
RHO_WATER = 1025.0  # kg/m^3 (MSS crossFlowDrag.m)
# Layout of the scratch vector ``w`` (size W_BETA + l): tau, alpha1_dot, d, the force sum, the load
# parts [bias, drift, wind, current, cross-flow], then beta. Offsets, not views: views cost reference
# counting.
W_TAU, W_A1D, W_D, W_F, W_PARTS, W_BETA = 0, 3, 6, 9, 12, 27
# The RBF layout after the law's parameters in ``ctl`` (dpexp.problem.controller_vector): a flag
# (1: centres on a per-dimension linspace with equal widths), the lower corner, the step, 1/h^2, the
# largest |log K_j|, then K_j = exp(-|kappa_j|^2 / h^2) (l entries).
R_FAST, R_LOW, R_STEP, R_IH2, R_LKMAX, R_K = 22, 23, 29, 35, 36, 37
# Beyond this the factorised exponentials could overflow or underflow: the generic path is used.
R_LIMIT = 600.0


@njit(cache=True, inline="always")
def wrap(e):
    """e wrapped to [-pi, pi) as dpexp.vessel.wrap; an angle already inside is returned as it is (the
    modulo, a libm call, only runs outside; inside, the result differs from (e + pi) % 2 pi - pi by at
    most one rounding of e + pi, below 4.5e-16 rad)."""
    if -np.pi <= e < np.pi:
        return e
    return (e + np.pi) % TWO_PI - np.pi


@njit(cache=True, inline="always")
def rbf(ctl, centers, iw2, s0, s1, s2, s3, s4, s5, w):
    """beta_j = exp(-|s - kappa_j|^2 / h_j^2) into w[W_BETA:] (Hu et al. 2019, eq. 19).

    With centres kappa_j = low + j step and one width h (the paper's layout, Sec. 4.1) it is
    factorised exactly: beta_j = C K_j q^j, C = exp((2 s.low - |s|^2) / h^2), q = exp(2 s.step / h^2),
    K_j = exp(-|kappa_j|^2 / h^2): two exponentials instead of l. The generic sum is used for any
    other layout and whenever a factor could leave the range of doubles (R_LIMIT).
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
        if abs(lc) + (n_l - 1) * abs(lq) + ctl[R_LKMAX] < R_LIMIT:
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

    Hu et al. (2019): z1, alpha1, z2 (eqs. 10-13), alpha1_dot analytic (eq. 14), RBF network (eq. 19),
    tau (eq. 23), h_r (eq. 24), delta_hat_dot (eq. 25), theta_dot with dead zone (eq. 26); the baseline
    (eqs. 36-37) drops the dead zone and h_r. ``eta`` is the position the law sees, c, s = cos, sin of
    eta[2]; nu = x[3:6], theta = x[9:9+3l] (row-major (3, l)), delta_hat = x[9+3l]; ``iw2`` = 1/h_j^2;
    ``ctl`` layout: dpexp.loop.C_*; alpha1_dot goes to w[W_A1D:], beta to w[W_BETA:].
    """
    kind = int(ctl[0])
    if kind == LAW_OPEN:
        for i in range(3):
            w[W_TAU + i] = ctl[19 + i]
            w[W_A1D + i] = 0.0
        return
    n_l = iw2.shape[0]
    u, v, r = x[3], x[4], x[5]
    z1x, z1y = eta[0] - eta_d[0], eta[1] - eta_d[1]
    z1r = wrap(eta[2] - eta_d[2])
    k1x, k1y, k1r = ctl[1] * z1x, ctl[2] * z1y, ctl[3] * z1r
    p = ctl[1] * (c * u - s * v)
    q = ctl[2] * (s * u + c * v)
    a0 = -(-s * k1x + c * k1y) * r - (c * p + s * q)
    a1 = -(-c * k1x - s * k1y) * r - (-s * p + c * q)
    a2 = -ctl[3] * r
    w[W_A1D], w[W_A1D + 1], w[W_A1D + 2] = a0, a1, a2
    z2x = u + (c * k1x + s * k1y)
    z2y = v + (-s * k1x + c * k1y)
    z2r = r + k1r
    t0 = -(c * z1x + s * z1y) - ctl[4] * z2x
    t1 = -(-s * z1x + c * z1y) - ctl[5] * z2y
    t2 = -z1r - ctl[6] * z2r
    rbf(ctl, centers, iw2, u, v, r, a0, a1, a2, w)
    robust = kind == LAW_PROPOSED
    o0 = _weights(x, dx, w, 9, n_l, robust and abs(z2x) < ctl[13], ctl[7], ctl[10], z2x)
    o1 = _weights(x, dx, w, 9 + n_l, n_l, robust and abs(z2y) < ctl[14], ctl[8], ctl[11], z2y)
    o2 = _weights(x, dx, w, 9 + 2 * n_l, n_l, robust and abs(z2r) < ctl[15], ctl[9], ctl[12], z2r)
    w[W_TAU], w[W_TAU + 1], w[W_TAU + 2] = t0 + o0, t1 + o1, t2 + o2
    last = 9 + 3 * n_l
    if not robust:
        dx[last] = 0.0
        return
    delta = x[last]
    nz2 = np.sqrt(z2x * z2x + z2y * z2y + z2r * z2r)
    gain = delta * delta / (delta * nz2 + ctl[16])
    w[W_TAU] -= z2x * gain
    w[W_TAU + 1] -= z2y * gain
    w[W_TAU + 2] -= z2r * gain
    dx[last] = ctl[17] * (nz2 - ctl[18] * delta)


@njit(cache=True, inline="always")
def _wind(pp, x, c, s, w):
    """Blendermann (1994) wind load into w[W_PARTS+6:], as dpexp.environment.wind.wind_force; c, s = cos,
    sin psi.

    cos(beta_w - psi) and sin(beta_w - psi) come from the stored cos, sin beta_w; cos g and sin |g| from
    the relative wind itself, so one atan2 is the only transcendental call.
    """
    o = W_PARTS + 6
    w[o] = w[o + 1] = w[o + 2] = 0.0
    speed = pp[P_WIND]
    if speed == 0.0:
        return
    cb, sb = pp[P_WIND + 10], pp[P_WIND + 11]
    u_rw = x[3] - speed * (cb * c + sb * s)
    v_rw = x[4] - speed * (sb * c - cb * s)
    v2 = u_rw * u_rw + v_rw * v_rw
    if v2 == 0.0:
        return
    vr = np.sqrt(v2)
    cg, sg = u_rw / vr, abs(v_rw) / vr  # cos g, sin |g| with g = -atan2(v_rw, u_rw)
    g = np.arctan2(abs(v_rw), u_rw)
    b = P_WIND
    AF, AL, sL, Loa, CDt, delta = pp[b + 2], pp[b + 3], pp[b + 4], pp[b + 5], pp[b + 6], pp[b + 9]
    cdl_af = pp[b + 7] if cg >= 0.0 else pp[b + 8]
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
    """Cross-flow drag of nu_r into w[W_PARTS+12:], as dpexp.environment.current.crossflow_drag."""
    o = W_PARTS + 12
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
    parts [bias, drift, wind, current, cross-flow] to w[W_PARTS:]; c, s = cos, sin psi."""
    o = W_PARTS
    w[o] = c * x[6] + s * x[7]
    w[o + 1] = -s * x[6] + c * x[7]
    w[o + 2] = x[8]
    for i in range(3):
        w[o + 3 + i] = drift[i]
    _wind(pp, x, c, s, w)
    vb0 = c * pp[P_VC] + s * pp[P_VC + 1]
    vb1 = -s * pp[P_VC] + c * pp[P_VC + 1]
    for i in range(3):
        w[o + 9 + i] = pp[P_D + 3 * i] * vb0 + pp[P_D + 3 * i + 1] * vb1
    _crossflow(pp, x[3] - vb0, x[4] - vb1, x[5], w)
    for i in range(3):
        w[W_D + i] = w[o + i] + w[o + 3 + i] + w[o + 6 + i] + w[o + 9 + i] + w[o + 12 + i]
