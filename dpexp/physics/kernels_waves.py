"""Compiled per-step wave terms: wave-frequency motion and drift from cached, contiguous coefficients.

The numpy originals are :func:`dpexp.physics.waves.wave_frequency_motion`, :func:`mean_drift` and
:func:`newman_drift` (exact trigonometry); :mod:`dpexp.core.reference` runs them in the same closed loop.

Per-run state is one (WAVE_ROWS.size(), K) array ``ws`` (structure of arrays, one contiguous row per
quantity: layout dpexp.numerics.layout.WAVE_ROWS), the phasors ``wz`` (2, K) and a small vector ``sc``
(WAVE_SC).
The heading interpolation is linear in the grid position u_k = Psi_k / dh - psi / dh, and every
component's u moves by the same amount as psi changes: with ds the shift since a reference heading, the
interpolated coefficient is exactly A_k - ds S_k (S_k the cell's slope) while ds stays in the component's
window, so the per-step work is streaming arithmetic, and the mean drift is O(1): sum A - ds sum S. When
ds leaves the common window (the intersection of all components' windows), only the components that
crossed a cell edge are re-interpolated, relative to the same reference (:func:`wave_update`); a full
refresh resets the reference every grid step.
"""

from __future__ import annotations

import sys

import numpy as np
from numba import njit

from dpexp.numerics import layout
from dpexp.numerics.jitcache import key_caches
from dpexp.numerics.layout import PHASORS, STATE, WAVE_ROWS, WAVE_SC, WAVE_SUMS, WAVE_TABLE

# Rows of ``ws`` (dpexp.numerics.layout.WAVE_ROWS), of ``sc`` (WAVE_SC), of the step's sums ``out``
# (WAVE_SUMS) and columns of the wave table (WAVE_TABLE). The phasors exp(j theta_k) are a separate (2, K)
# array ``wz`` (rows PHASORS: Re, Im): the per-step loop writes only there, so the compiler can vectorise it
# (one overlap check between ``wz`` and ``ws``). The ship's position is read from the state x (STATE).
WS_ER, WS_EI, WS_KC, WS_KS = WAVE_ROWS.offsets("rot_re", "rot_im", "k_cos", "k_sin")
WS_ARE, WS_AIM, WS_SRE, WS_SIM = WAVE_ROWS.offsets("A_re", "A_im", "S_re", "S_im")
WS_N, WS_NS, WS_LO, WS_HI = WAVE_ROWS.offsets("newman", "newman_slope", "lo", "hi")
WS_MD, WS_MDS = WAVE_ROWS.offsets("drift", "drift_slope")
SC_REF, SC_LO, SC_HI, SC_X, SC_Y = WAVE_SC.offsets("ref", "lo", "hi", "x", "y")
SC_D, SC_DS = WAVE_SC.offsets("drift", "drift_slope")
O_MOTION, O_DZ, O_Z = WAVE_SUMS.offsets("motion", "newman_dz", "newman_z")
T_RE, T_IM, T_DRIFT = WAVE_TABLE.offsets("re", "im", "drift")
Z_RE, Z_IM = PHASORS.offsets("re", "im")
X_ETA = STATE.offset("eta")
# fastmath subset of the reduction loops: reassociation lets LLVM vectorise the sums (SIMD lanes
# add in a different order), contraction allows fused multiply-adds. Deterministic on one machine.
FAST = {"reassoc", "contract"}


@njit(cache=True, nogil=True)
def wave_init(plant, x, t, dt, ws, wz, sc):
    """Exact phasors z_k = exp(j theta_k) at (t, x, y), the rotations exp(j w_k dt), the coefficients."""
    for k in range(plant.w_omega.shape[0]):
        xi = x[X_ETA] * plant.w_cos[k] + x[X_ETA + 1] * plant.w_sin[k]
        th = plant.w_omega[k] * t + plant.w_phase[k] - plant.w_k[k] * xi
        wz[Z_RE, k], wz[Z_IM, k] = np.cos(th), np.sin(th)
        ws[WS_ER, k], ws[WS_EI, k] = np.cos(plant.w_omega[k] * dt), np.sin(plant.w_omega[k] * dt)
        ws[WS_KC, k] = plant.w_k[k] * plant.w_cos[k]
        ws[WS_KS, k] = plant.w_k[k] * plant.w_sin[k]
    sc[SC_X], sc[SC_Y] = x[X_ETA], x[X_ETA + 1]
    shift = (x[X_ETA + 2] / plant.w_dh) % plant.w_tab.shape[1]
    wave_refresh(plant.w_tab, plant.w_pos, plant.w_amp, shift, ws, sc)


@njit(cache=True, nogil=True)
def wave_refresh(tab, pos, amp, shift, ws, sc):
    """Every component interpolated at the grid shift psi / dh, which becomes the reference, and the
    window (``tab``, ``pos``, ``amp``: the Plant's w_tab, w_pos, w_amp)."""
    sc[SC_REF] = shift
    for k in range(pos.shape[0]):
        _interpolate(tab, pos, amp, k, shift, 0.0, ws)
    _window(ws, sc)


@njit(cache=True, nogil=True)
def wave_update(tab, pos, amp, shift, ds, ws, sc):
    """At ds = shift - reference outside the window: re-interpolate only the components that left their
    cell (still relative to the same reference), then the window and the drift sums. A full
    :func:`wave_refresh` instead once |ds| exceeds one grid step (bounds the cancellation in A - ds S,
    and covers psi wrapping)."""
    if abs(ds) > 1.0:
        wave_refresh(tab, pos, amp, shift, ws, sc)
        return
    for k in range(pos.shape[0]):
        if not (ws[WS_LO, k] <= ds <= ws[WS_HI, k]):
            _interpolate(tab, pos, amp, k, shift, ds, ws)
    _window(ws, sc)


@njit(cache=True, inline="always")
def _interpolate(tab, pos, amp, k, shift, ds, ws):
    """Component k's cell at the grid shift ``shift`` = reference + ds, written relative to the reference:
    a_k (Re H, Im H)(ds') = A_k - ds' S_k exactly for every ds' in [WS_LO, WS_HI] (linear in heading on
    the cell); likewise the mean drift d_k - ds' d'_k and Newman's coefficients divided by a_k."""
    n_h = tab.shape[1]
    u = pos[k] - shift  # w_pos in [0, n_h): u in (-n_h, n_h)
    if u < 0.0:
        u += n_h
    i0 = int(u)
    f = u - i0
    if i0 >= n_h:
        i0 -= n_h
    i1 = i0 + 1 if i0 + 1 < n_h else 0
    ws[WS_LO, k], ws[WS_HI, k] = ds + f - 1.0, ds + f
    g = f + ds
    a = amp[k]
    inv = 1.0 / a if a > 0.0 else 0.0
    for m in range(3):
        slope = tab[k, i1, T_RE + m] - tab[k, i0, T_RE + m]
        ws[WS_ARE + m, k] = a * (tab[k, i0, T_RE + m] + g * slope)
        ws[WS_SRE + m, k] = a * slope
        slope = tab[k, i1, T_IM + m] - tab[k, i0, T_IM + m]
        ws[WS_AIM + m, k] = a * (tab[k, i0, T_IM + m] + g * slope)
        ws[WS_SIM + m, k] = a * slope
        slope = tab[k, i1, T_DRIFT + m] - tab[k, i0, T_DRIFT + m]
        d = tab[k, i0, T_DRIFT + m] + g * slope
        ws[WS_MD + m, k], ws[WS_MDS + m, k] = d, slope
        ws[WS_N + m, k] = d * inv
        ws[WS_NS + m, k] = slope * inv


@njit(cache=True, inline="always")
def _window(ws, sc):
    """The common window [max WS_LO, min WS_HI] of ds, and the mean-drift sums sum d_k, sum d'_k."""
    lo, hi = -np.inf, np.inf
    for i in range(3):
        sc[SC_D + i] = sc[SC_DS + i] = 0.0
    for k in range(ws.shape[1]):
        lo, hi = max(lo, ws[WS_LO, k]), min(hi, ws[WS_HI, k])
        for m in range(3):
            sc[SC_D + m] += ws[WS_MD + m, k]
            sc[SC_DS + m] += ws[WS_MDS + m, k]
    sc[SC_LO], sc[SC_HI] = lo, hi


@njit(cache=True, inline="always", fastmath=FAST)
def _turn(ws, wz, k, dx, dy):
    """Phasor k turned by exp(-j e), e = k_k (dx cos Psi_k + dy sin Psi_k) (6th-order series, |e| << 1),
    returned as (cos, sin) of its phase, and stored advanced by exp(j w_k dt) for the next step."""
    e = ws[WS_KC, k] * dx + ws[WS_KS, k] * dy
    e2 = e * e
    cr = 1.0 - e2 * (0.5 - e2 * (1.0 / 24.0 - e2 / 720.0))
    ci = -e * (1.0 - e2 * (1.0 / 6.0 - e2 / 120.0))
    cs = wz[Z_RE, k] * cr - wz[Z_IM, k] * ci
    sn = wz[Z_RE, k] * ci + wz[Z_IM, k] * cr
    wz[Z_RE, k] = cs * ws[WS_ER, k] - sn * ws[WS_EI, k]
    wz[Z_IM, k] = cs * ws[WS_EI, k] + sn * ws[WS_ER, k]
    return cs, sn


@njit(cache=True, inline="always", fastmath=FAST)
def _motion(ws, k, i, ds, cs, sn):
    """a_k Im(H_ik z_k) for DOF i, z_k = cs + j sn, H_ik = (A - ds S) / a_k at the current heading."""
    return ((ws[WS_ARE + i, k] - ds * ws[WS_SRE + i, k]) * sn
            + (ws[WS_AIM + i, k] - ds * ws[WS_SIM + i, k]) * cs)


@njit(cache=True, inline="always", fastmath=FAST)
def _advance(ws, wz, dx, dy, ds, out):
    """Turn every phasor for the ship's move (dx, dy), sum a_k Im(H_k z_k) into out[O_MOTION:], advance by dt.

    exp(-j k_k dxi), dxi = dx cos Psi_k + dy sin Psi_k, is a 6th-order series (|k dxi| << 1, error below
    1e-14 per step); wave_init resets the phasors exactly every block. H_k = (A_k - ds S_k) / a_k.
    """
    w0 = w1 = w2 = 0.0
    for k in range(ws.shape[1]):
        cs, sn = _turn(ws, wz, k, dx, dy)
        w0 += _motion(ws, k, 0, ds, cs, sn)
        w1 += _motion(ws, k, 1, ds, cs, sn)
        w2 += _motion(ws, k, 2, ds, cs, sn)
    out[O_MOTION], out[O_MOTION + 1], out[O_MOTION + 2] = w0, w1, w2


@njit(cache=True, inline="always", fastmath=FAST)
def _advance_newman(ws, wz, amp, dx, dy, ds, out):
    """:func:`_advance` plus Newman's sums: out[O_DZ:] = Re, Im of sum_j zeta_j D_j e^{j theta_j} (surge,
    sway, yaw), out[O_Z:] = Re, Im of sum_k zeta_k e^{j theta_k} (Newman 1974; layout WAVE_SUMS)."""
    w0 = w1 = w2 = ar0 = ai0 = ar1 = ai1 = ar2 = ai2 = br = bi = 0.0
    for k in range(ws.shape[1]):
        cs, sn = _turn(ws, wz, k, dx, dy)
        w0 += _motion(ws, k, 0, ds, cs, sn)
        w1 += _motion(ws, k, 1, ds, cs, sn)
        w2 += _motion(ws, k, 2, ds, cs, sn)
        d0 = ws[WS_N, k] - ds * ws[WS_NS, k]
        d1 = ws[WS_N + 1, k] - ds * ws[WS_NS + 1, k]
        d2 = ws[WS_N + 2, k] - ds * ws[WS_NS + 2, k]
        ar0 += d0 * cs
        ai0 += d0 * sn
        ar1 += d1 * cs
        ai1 += d1 * sn
        ar2 += d2 * cs
        ai2 += d2 * sn
        br += amp[k] * cs
        bi += amp[k] * sn
    out[O_MOTION], out[O_MOTION + 1], out[O_MOTION + 2] = w0, w1, w2
    out[O_DZ], out[O_DZ + 1], out[O_DZ + 2], out[O_DZ + 3] = ar0, ai0, ar1, ai1
    out[O_DZ + 4], out[O_DZ + 5] = ar2, ai2
    out[O_Z], out[O_Z + 1] = br, bi


@njit(cache=True, nogil=True, inline="always")
def wave_step(tab, pos, amp, dh, newman, x, c, s, ws, wz, sc, out, wf, drift):
    """Wave-frequency motion eta_WF (earth axes for x, y) and the wave drift (body) at t_k.

    eta_WF,i = sum_k zeta_k Im(H_ik(beta_k) exp(j theta_k)), theta_k = w_k t + phi_k - k_k (x cos Psi_k
    + y sin Psi_k), beta_k = Psi_k - psi (README physics); H and the drift are linear in beta on the
    wave field's periodic heading grid. The drift is the mean drift sum_k zeta_k^2 D_k, or with
    ``newman`` Newman's slowly varying drift Re[(sum_j zeta_j D_j e^{j theta_j})
    conj(sum_k zeta_k e^{j theta_k})] (Newman 1974). ``tab``, ``pos``, ``amp``, ``dh`` are the Plant's
    w_tab, w_pos, w_amp, w_dh; c, s = cos, sin of psi (in the state x, layout STATE); ``ws``, ``wz``,
    ``sc``: the wave state; ``out``: scratch of layout WAVE_SUMS.
    """
    for i in range(3):
        wf[i] = drift[i] = 0.0
    if ws.shape[1] == 0:
        return
    shift = (x[X_ETA + 2] / dh) % tab.shape[1]
    ds = shift - sc[SC_REF]
    if not (sc[SC_LO] <= ds <= sc[SC_HI]):
        wave_update(tab, pos, amp, shift, ds, ws, sc)
        ds = shift - sc[SC_REF]
    dx, dy = x[X_ETA] - sc[SC_X], x[X_ETA + 1] - sc[SC_Y]
    sc[SC_X], sc[SC_Y] = x[X_ETA], x[X_ETA + 1]
    if newman:
        _advance_newman(ws, wz, amp, dx, dy, ds, out)
        for i in range(3):
            drift[i] = out[O_DZ + 2 * i] * out[O_Z] + out[O_DZ + 2 * i + 1] * out[O_Z + 1]
    else:
        _advance(ws, wz, dx, dy, ds, out)
        for i in range(3):
            drift[i] = sc[SC_D + i] - ds * sc[SC_DS + i]
    wf[0] = c * out[O_MOTION] - s * out[O_MOTION + 1]
    wf[1] = s * out[O_MOTION] + c * out[O_MOTION + 1]
    wf[2] = out[O_MOTION + 2]


# Offsets above come from dpexp.numerics.layout: the numba cache of every function here is keyed on both
# sources.
CACHE_KEYED = key_caches(sys.modules[__name__], (sys.modules[__name__], layout))
