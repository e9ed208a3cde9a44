"""Per-step helpers of the compiled loop (dpexp.core.loop): the stage trigonometry, the fluid memory, the
metric accumulators, the RK4 stage, the sensor filter chain and the health check. Inlined into
run_block; their offsets come from dpexp.numerics.layout.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from dpexp.numerics.angles import wrap
from dpexp.numerics.layout import ACC, HEADING, MEMORY_PAIR, PLANT, SCRATCH, STATE

P_VC = PLANT.offset("v_c")
W_TAU, W_F = SCRATCH.offsets("tau", "force")
X_ETA, X_NU = STATE.offsets("eta", "nu")
A_ABS, A_ABS_OUT, A_ENERGY, A_T_OUT = ACC.offsets("abs_error", "abs_error_out", "energy", "t_out")
H_COS, H_SIN, H_PSI = HEADING.offsets("cos", "sin", "psi")
M_I, M_J, M_OFF, M_ORDER, M_AOFF = MEMORY_PAIR.offsets("i", "j", "offset", "order", "a_offset")


@njit(cache=True, inline="always")
def cos_sin(psi, cs0):
    """cos, sin of a stage's psi from those of the step's psi0 = cs0[H_PSI] (layout HEADING) by the angle
    sum, with series for the increment d = psi - psi0 (|d| < 1e-2 rad: truncation below 1e-20); directly
    otherwise."""
    d = psi - cs0[H_PSI]
    if abs(d) >= 1e-2:
        return np.cos(psi), np.sin(psi)
    d2 = d * d
    cd = 1.0 - d2 * (0.5 - d2 * (1.0 / 24.0 - d2 * (1.0 / 720.0 - d2 / 40320.0)))
    sd = d * (1.0 - d2 * (1.0 / 6.0 - d2 * (1.0 / 120.0 - d2 / 5040.0)))
    return cs0[H_COS] * cd - cs0[H_SIN] * sd, cs0[H_SIN] * cd + cs0[H_COS] * sd


@njit(cache=True, inline="always")
def memory(x, dx, w, c, s, pp, fm, base):
    """Fluid memory: mu_i = sum_j C_ij x_ij subtracted from the force sum, x_ij_dot = A_ij x_ij +
    B_ij nu_r,j for the state-space fits (dpexp.core.problem.memory_arrays; rows of ``idx``: layout
    MEMORY_PAIR), states from x[base] (STATE's memory)."""
    idx, A, B, C = fm
    nu_r0 = x[X_NU] - (c * pp[P_VC] + s * pp[P_VC + 1])
    nu_r1 = x[X_NU + 1] - (-s * pp[P_VC] + c * pp[P_VC + 1])
    for p in range(idx.shape[0]):
        i, j, off = idx[p, M_I], idx[p, M_J], idx[p, M_OFF]
        n, aoff = idx[p, M_ORDER], idx[p, M_AOFF]
        u = nu_r0 if j == 0 else (nu_r1 if j == 1 else x[X_NU + 2])
        mu = 0.0
        for a in range(n):
            mu += C[off + a] * x[base + off + a]
            acc = B[off + a] * u
            for b in range(n):
                acc += A[aoff + a * n + b] * x[base + off + b]
            dx[base + off + a] = acc
        w[W_F + i] -= mu


@njit(cache=True, inline="always")
def accumulate(acc, x, w, eta_d, band, t, dt):
    """Rectangle-rule integrals of |e| and tau^2 (tau in w[W_TAU:]), and the last time outside the band
    (layout ACC)."""
    outside = False
    for i in range(3):
        e = x[X_ETA + i] - eta_d[i]
        if i == 2:
            e = wrap(e)
        acc[A_ABS + i] += abs(e) * dt
        acc[A_ENERGY + i] += w[W_TAU + i] * w[W_TAU + i] * dt
        if abs(e) > band[i]:
            outside = True
    if outside:
        acc[A_T_OUT] = t + dt
        for i in range(3):
            acc[A_ABS_OUT + i] = acc[A_ABS + i]


@njit(cache=True, inline="always")
def stage(x, k, h, out):
    for i in range(x.shape[0]):
        out[i] = x[i] + h * k[i]


@njit(cache=True, inline="always")
def filter_step(filt, xf, meas, out, new):
    """One step of the discretised filter chain per channel: y = C x + D u, x <- A x + B u."""
    Ad, Bd, Cd, Dd, _ = filt
    n = xf.shape[1]
    for i in range(3):
        y = Dd[i] * meas[i]
        for m in range(n):
            y += Cd[i, m] * xf[i, m]
            acc = Bd[i, m] * meas[i]
            for q in range(n):
                acc += Ad[i, m, q] * xf[i, q]
            new[m] = acc
        for m in range(n):
            xf[i, m] = new[m]
        out[i] = y


@njit(cache=True, inline="always")
def healthy(x, max_pos, max_vel):
    """Every state finite (x * 0 is 0 for a finite x, NaN otherwise: one vectorisable sum) and the
    position and velocity within their limits."""
    nan = 0.0
    for i in range(x.shape[0]):
        nan += x[i] * 0.0
    return (nan == 0.0 and abs(x[X_ETA]) <= max_pos and abs(x[X_ETA + 1]) <= max_pos
            and abs(x[X_NU]) <= max_vel and abs(x[X_NU + 1]) <= max_vel and abs(x[X_NU + 2]) <= max_vel)
