"""The compiled closed loop (numba): one block of fixed-step RK4 steps of plant, environment, sensors
and control law, and the layouts of its arrays. dpexp.engine drives it; dpexp.reference is the plain
numpy implementation of the same loop that tests compare against.

One step (README physics): at t_k the environment's held parts (bias noise, wave drift, sensor sample)
are formed; the measurement eta_LF + eta_WF + noise passes the exactly discretised filter chain; then
RK4 integrates eta, nu, the bias b and the law's adaptive state together, the law seeing the held
filtered eta and the true low-frequency nu at every stage. Without any sensor effect
(``Problem.sampled`` False) the law sees the true state at every stage: a continuous closed loop.

Every array the loop touches is borrowed (dpexp.borrow), so no reference counting happens per step.
"""

from __future__ import annotations

import hashlib
import sys
from pathlib import Path

import numpy as np
from numba import njit

from dpexp import borrow as borrow_module
from dpexp import kernels, kernels_waves
from dpexp.borrow import borrow
from dpexp.kernels import (
    P_D,
    P_E,
    P_MINV,
    P_TINV,
    P_VC,
    W_A1D,
    W_BETA,
    W_D,
    W_F,
    W_PARTS,
    W_TAU,
    environment_loads,
    law,
    wrap,
)
from dpexp.kernels_waves import SC_SIZE, wave_init, wave_step

# Layout of the controller parameter vector (see dpexp.problem.controller_vector).
C_LAW, C_K1, C_K2, C_GAM, C_SIG, C_DZ = 0, 1, 4, 7, 10, 13
C_RHO, C_G1, C_G2, C_TAU, C_SIZE = 16, 17, 18, 19, 22
# Layout of the accumulators (metrics at full step rate).
A_ABS, A_ABS_OUT, A_ENERGY, A_T_OUT, A_SIZE = 0, 3, 6, 9, 10
# Columns of the per-sample log (everything but theta).
(L_ETA, L_NU, L_MEAS, L_ETAC, L_NUC, L_A1D, L_TAU, L_DIST, L_BIAS, L_DRIFT, L_WIND, L_CUR, L_XFLOW,
 L_WF) = range(0, 42, 3)
L_DELTA, L_SIZE = 42, 43
# Rows of the per-run workspace (see workspace()): the RK4 slopes and stage, the scratch w (layout
# dpexp.kernels.W_*), the held short vectors, the wave scratch, the filter's next state, the wave
# state vector (layout dpexp.kernels_waves.SC_*), cos, sin of psi at the step's start and that psi.
(R_K1, R_K2, R_K3, R_K4, R_XS, R_W, R_ETAC, R_MEAS, R_WF, R_DRIFT, R_WB, R_CS, R_WOUT, R_FNEW, R_SC,
 R_CS0, R_ROWS) = range(17)
STATUS_OK, STATUS_DIVERGED = 0, 1


@njit(cache=True, inline="always")
def _rhs(x, dx, w, eta_c, cs_c, sampled, w_b, drift, pp, ctl, centers, iw2, eta_d, fm, cs0):
    """Closed-loop x_dot into ``dx``.

    ``w`` is scratch (layout dpexp.kernels.W_*): after the call it holds tau and the load parts.
    ``cs_c`` holds cos, sin of the held eta_c[2] (sampled sensors); without them the law sees x itself.
    ``cs0`` = cos, sin of psi at the step's start and that psi (:func:`_cos_sin`).
    """
    c, s = _cos_sin(x[2], cs0)
    cc, sc = cs_c[0], cs_c[1]
    if not sampled:
        for i in range(3):
            eta_c[i] = x[i]
        cc, sc = c, s
    law(ctl, centers, iw2, eta_c, cc, sc, x, dx, eta_d, w)
    environment_loads(pp, x, c, s, drift, w)
    dx[0] = c * x[3] - s * x[4]
    dx[1] = s * x[3] + c * x[4]
    dx[2] = x[5]
    for i in range(3):
        Di = P_D + 3 * i
        w[W_F + i] = w[W_TAU + i] + w[W_D + i] - (pp[Di] * x[3] + pp[Di + 1] * x[4] + pp[Di + 2] * x[5])
    if fm[0].shape[0] > 0:
        _memory(x, dx, w, c, s, pp, fm, 10 + 3 * iw2.shape[0])
    for i in range(3):
        Mi = P_MINV + 3 * i
        dx[3 + i] = pp[Mi] * w[W_F] + pp[Mi + 1] * w[W_F + 1] + pp[Mi + 2] * w[W_F + 2]
        dx[6 + i] = -x[6 + i] * pp[P_TINV + i] + pp[P_E + i] * w_b[i]


@njit(cache=True, inline="always")
def _cos_sin(psi, cs0):
    """cos, sin of a stage's psi from those of the step's psi0 = cs0[2] by the angle sum, with series
    for the increment d = psi - psi0 (|d| < 1e-2 rad: truncation below 1e-20); directly otherwise."""
    d = psi - cs0[2]
    if abs(d) >= 1e-2:
        return np.cos(psi), np.sin(psi)
    d2 = d * d
    cd = 1.0 - d2 * (0.5 - d2 * (1.0 / 24.0 - d2 * (1.0 / 720.0 - d2 / 40320.0)))
    sd = d * (1.0 - d2 * (1.0 / 6.0 - d2 * (1.0 / 120.0 - d2 / 5040.0)))
    return cs0[0] * cd - cs0[1] * sd, cs0[1] * cd + cs0[0] * sd


@njit(cache=True, inline="always")
def _memory(x, dx, w, c, s, pp, fm, base):
    """Fluid memory: mu_i = sum_j C_ij x_ij subtracted from the force sum, x_ij_dot = A_ij x_ij +
    B_ij nu_r,j for the state-space fits (dpexp.problem.memory_arrays), states from x[base]."""
    idx, A, B, C = fm
    nu_r0 = x[3] - (c * pp[P_VC] + s * pp[P_VC + 1])
    nu_r1 = x[4] - (-s * pp[P_VC] + c * pp[P_VC + 1])
    for p in range(idx.shape[0]):
        i, j, off, n, aoff = idx[p, 0], idx[p, 1], idx[p, 2], idx[p, 3], idx[p, 4]
        u = nu_r0 if j == 0 else (nu_r1 if j == 1 else x[5])
        mu = 0.0
        for a in range(n):
            mu += C[off + a] * x[base + off + a]
            acc = B[off + a] * u
            for b in range(n):
                acc += A[aoff + a * n + b] * x[base + off + b]
            dx[base + off + a] = acc
        w[W_F + i] -= mu


@njit(cache=True, inline="always")
def _accumulate(acc, x, w, eta_d, band, t, dt):
    """Rectangle-rule integrals of |e| and tau^2 (tau in w[W_TAU:]), and the last time outside the band."""
    outside = False
    for i in range(3):
        e = x[i] - eta_d[i]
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
def _stage(x, k, h, out):
    for i in range(x.shape[0]):
        out[i] = x[i] + h * k[i]


@njit(cache=True, nogil=True, fastmath={"reassoc", "contract"})
def run_block(k0, k1, n_steps, log_every, row0, dt, x, xf, acc, noise_s, noise_b, log, log_theta, work,
              wstate, wphase, plant, sens, ctl, centers, iw2, eta_d, band, max_pos, max_vel):
    """Advance steps k0..k1-1 (and log t_{n_steps} when k1 == n_steps); returns (status, steps done).

    Sample k // log_every goes to row k // log_every - ``row0`` of ``log``/``log_theta``: the whole run's
    log with ``row0`` = 0, or a buffer of one block's samples (dpexp.engine's streamed runs).

    ``x`` (state), ``xf`` (filter states, (3, order)), ``acc`` and the workspaces ``work`` (rows R_*) and
    ``wstate``, ``wphase`` (the wave state: dpexp.kernels_waves.WS_* rows, the phasors) are updated in
    place; noise rows are the block's standard normal draws; ``log``/``log_theta`` are the run's
    preallocated logs; ``iw2`` = 1 / h_j^2. Every array is the caller's, so the loop works on borrowed
    views (dpexp.borrow).
    """
    x, xf, acc, noise_s, noise_b = borrow(x), borrow(xf), borrow(acc), borrow(noise_s), borrow(noise_b)
    log, log_theta, v, ws, wz = borrow(log), borrow(log_theta), borrow(work), borrow(wstate), borrow(wphase)
    ctl, centers, iw2, eta_d, band = borrow(ctl), borrow(centers), borrow(iw2), borrow(eta_d), borrow(band)
    pp = borrow(plant.pp)
    fm = (borrow(plant.fm_idx), borrow(plant.fm_A), borrow(plant.fm_B), borrow(plant.fm_C))
    wv = (borrow(plant.w_tab), borrow(plant.w_pos), borrow(plant.w_amp))
    filt = (borrow(sens.Ad), borrow(sens.Bd), borrow(sens.Cd), borrow(sens.Dd), borrow(sens.noise_std))
    n, n_l, sampled = x.shape[0], iw2.shape[0], sens.sampled
    k1_, k2_, k3_, k4_, xs = v[R_K1, :n], v[R_K2, :n], v[R_K3, :n], v[R_K4, :n], v[R_XS, :n]
    w, eta_c, cs_c = v[R_W, :W_BETA + n_l], v[R_ETAC, :3], v[R_CS, :2]
    w_b, drift = v[R_WB, :3], v[R_DRIFT, :3]
    sc, empty, cs0 = v[R_SC, :SC_SIZE], v[R_SC, :0], v[R_CS0, :3]
    wave_init(plant, x, k0 * dt, dt, ws, wz, sc)
    sq = 1.0 / np.sqrt(dt)  # white noise of unit intensity, held over the step
    last = k1 + 1 if k1 == n_steps else k1
    for k in range(k0, last):
        _sense(k - k0, x, v, ws, wz, sc, wv, plant.w_dh, plant.w_newman, filt, xf, sens.wave_on, sampled,
               noise_s, noise_b, sq)
        logging = k % log_every == 0
        row = log[k // log_every - row0] if logging else empty
        _rhs(x, k1_, w, eta_c, cs_c, sampled, w_b, drift, pp, ctl, centers, iw2, eta_d, fm, cs0)
        if logging:
            _log_state(row, log_theta[k // log_every - row0], x, v, w, n_l)
        if k == n_steps:
            break
        _accumulate(acc, x, w, eta_d, band, k * dt, dt)
        _stage(x, k1_, 0.5 * dt, xs)
        _rhs(xs, k2_, w, eta_c, cs_c, sampled, w_b, drift, pp, ctl, centers, iw2, eta_d, fm, cs0)
        _stage(x, k2_, 0.5 * dt, xs)
        _rhs(xs, k3_, w, eta_c, cs_c, sampled, w_b, drift, pp, ctl, centers, iw2, eta_d, fm, cs0)
        _stage(x, k3_, dt, xs)
        _rhs(xs, k4_, w, eta_c, cs_c, sampled, w_b, drift, pp, ctl, centers, iw2, eta_d, fm, cs0)
        for i in range(n):
            x[i] += dt / 6.0 * (k1_[i] + 2.0 * k2_[i] + 2.0 * k3_[i] + k4_[i])
        if not _healthy(x, max_pos, max_vel):
            return STATUS_DIVERGED, k + 1
    return STATUS_OK, last


@njit(cache=True, inline="always")
def _sense(j, x, v, ws, wz, sc, wv, dh, newman, filt, xf, wave_on, sampled, noise_s, noise_b, sq):
    """The held parts of step j of the block: wave motion and drift, the measurement, the filtered
    eta_c (and its cos, sin) and the bias noise w_b = noise / sqrt(dt) (``sq`` = 1 / sqrt(dt); rows of
    ``v``)."""
    meas, wf, eta_c, w_b = v[R_MEAS, :3], v[R_WF, :3], v[R_ETAC, :3], v[R_WB, :3]
    c, s = np.cos(x[2]), np.sin(x[2])
    v[R_CS0, 0], v[R_CS0, 1], v[R_CS0, 2] = c, s, x[2]
    wave_step(wv[0], wv[1], wv[2], dh, newman, x, c, s, ws, wz, sc, v[R_WOUT, :11], wf, v[R_DRIFT, :3])
    sample = j < noise_s.shape[0]
    nstd = filt[4]
    for i in range(3):
        meas[i] = x[i] + wave_on * wf[i] + (nstd[i] * noise_s[j, i] if sample else 0.0)
        w_b[i] = noise_b[j, i] * sq if sample else 0.0
    if sampled:
        _filter(filt, xf, meas, eta_c, v[R_FNEW, :xf.shape[1]])
        v[R_CS, 0], v[R_CS, 1] = np.cos(eta_c[2]), np.sin(eta_c[2])


@njit(cache=True, inline="always")
def _log_state(row, theta_row, x, v, w, n_l):
    """One log sample: the state, the measurement, what the law saw, tau and the loads (``w`` as the
    first RK4 stage left it), and theta."""
    for i in range(3):
        row[L_ETA + i] = x[i]
        row[L_NU + i] = x[3 + i]
        row[L_MEAS + i] = v[R_MEAS, i]
        row[L_WF + i] = v[R_WF, i]
        row[L_ETAC + i] = v[R_ETAC, i]
        row[L_NUC + i] = x[3 + i]
        row[L_A1D + i] = w[W_A1D + i]
        row[L_TAU + i] = w[W_TAU + i]
        row[L_DIST + i] = w[W_D + i]
    for i in range(15):
        row[L_BIAS + i] = w[W_PARTS + i]
    row[L_DELTA] = x[9 + 3 * n_l]
    for i in range(3):
        for m in range(n_l):
            theta_row[i, m] = x[9 + i * n_l + m]


@njit(cache=True, inline="always")
def _filter(filt, xf, meas, out, new):
    """One step of the discretised filter chain per channel: y = C x + D u, x <- A x + B u."""
    Ad, Bd, Cd, Dd = filt[0], filt[1], filt[2], filt[3]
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
def _healthy(x, max_pos, max_vel):
    """Every state finite (x * 0 is 0 for a finite x, NaN otherwise: one vectorisable sum) and the
    position and velocity within their limits."""
    nan = 0.0
    for i in range(x.shape[0]):
        nan += x[i] * 0.0
    return (nan == 0.0 and abs(x[0]) <= max_pos and abs(x[1]) <= max_pos and abs(x[3]) <= max_vel
            and abs(x[4]) <= max_vel and abs(x[5]) <= max_vel)


def _key_cache_on_sources(dispatcher, modules) -> bool:
    """Key ``dispatcher``'s numba cache on the sources of all ``modules``; True if it took effect.

    numba stamps a cached function with its own file's time and size only; run_block inlines kernels
    from other files, so after an edit there numba would silently load the old compiled loop. The
    stamp (numba.core.caching.IndexDataCacheFile._source_stamp) becomes a hash of every source.
    """
    digest = hashlib.sha256(b"".join(Path(m.__file__).read_bytes() for m in modules)).hexdigest()
    cache_file = getattr(getattr(dispatcher, "_cache", None), "_cache_file", None)
    if cache_file is None or not hasattr(cache_file, "_source_stamp"):
        return False
    cache_file._source_stamp = digest
    return True


KERNEL_MODULES = (sys.modules[__name__], kernels, kernels_waves, borrow_module)
CACHE_KEYED = _key_cache_on_sources(run_block, KERNEL_MODULES)
