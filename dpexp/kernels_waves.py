"""Compiled per-step wave terms: wave-frequency motion and drift from cached, contiguous coefficients.

The numpy originals are :func:`dpexp.environment.waves.wave_frequency_motion`, :func:`mean_drift` and
:func:`newman_drift` (exact trigonometry); :mod:`dpexp.reference` runs them in the same closed loop.

Per-run state is one (WS_ROWS, K) array ``ws`` (structure of arrays, one contiguous row per quantity)
and a small vector ``sc`` (layout SC_*). The heading interpolation is linear in the grid position
u_k = Psi_k / dh - psi / dh, and every component's u moves by the same amount as psi changes: while psi
stays within the window where no component crosses a cell edge, the interpolated coefficient is
exactly A_k - ds S_k (ds the shift since the last refresh, S_k the cell's slope), so the per-step work
is streaming arithmetic, and the mean drift is O(1): sum A - ds sum S. The window is recomputed at each
refresh (the smallest distance of any component to its cell edge).
"""

from __future__ import annotations

import numpy as np
from numba import njit

# Rows of ``ws``: phasor exp(j theta_k), per-step rotation exp(j w_k dt), k_k cos Psi_k, k_k sin Psi_k,
# then a_k (Re H, Im H) at the refresh heading (6 rows) and their slopes per grid step (6 rows), then the
# Newman coefficients D_k / a_k (3 rows) and their slopes (3 rows).
WS_ZR, WS_ZI, WS_ER, WS_EI, WS_KC, WS_KS = 0, 1, 2, 3, 4, 5
WS_A, WS_S, WS_N, WS_NS, WS_ROWS = 6, 12, 18, 21, 24
# Layout of ``sc``: shift at the refresh, window [lo, hi] of ds, the ship's last x, y, sum of the mean
# drift at the refresh (3) and of its slopes (3).
SC_REF, SC_LO, SC_HI, SC_X, SC_Y, SC_D, SC_DS, SC_SIZE = 0, 1, 2, 3, 4, 5, 8, 11
# fastmath subset of the reduction loops: reassociation lets LLVM vectorise the sums (SIMD lanes
# add in a different order), contraction allows fused multiply-adds. Deterministic on one machine.
FAST = {"reassoc", "contract"}


@njit(cache=True, nogil=True)
def wave_init(plant, x, t, dt, ws, sc):
    """Exact phasors z_k = exp(j theta_k) at (t, x, y), the rotations exp(j w_k dt), the coefficients."""
    for k in range(plant.w_omega.shape[0]):
        xi = x[0] * plant.w_cos[k] + x[1] * plant.w_sin[k]
        th = plant.w_omega[k] * t + plant.w_phase[k] - plant.w_k[k] * xi
        ws[WS_ZR, k], ws[WS_ZI, k] = np.cos(th), np.sin(th)
        ws[WS_ER, k], ws[WS_EI, k] = np.cos(plant.w_omega[k] * dt), np.sin(plant.w_omega[k] * dt)
        ws[WS_KC, k] = plant.w_k[k] * plant.w_cos[k]
        ws[WS_KS, k] = plant.w_k[k] * plant.w_sin[k]
    sc[SC_X], sc[SC_Y] = x[0], x[1]
    wave_refresh(plant.w_tab, plant.w_pos, plant.w_amp, (x[2] / plant.w_dh) % plant.w_tab.shape[1], ws, sc)


@njit(cache=True, nogil=True)
def wave_refresh(tab, pos, amp, shift, ws, sc):
    """Interpolated coefficients of every component at the grid shift psi / dh, and their window
    (``tab``, ``pos``, ``amp``: the Plant's w_tab, w_pos, w_amp)."""
    n_h = tab.shape[1]
    lo, hi = -np.inf, np.inf
    for i in range(3):
        sc[SC_D + i] = sc[SC_DS + i] = 0.0
    for k in range(pos.shape[0]):
        u = pos[k] - shift  # w_pos in [0, n_h): u in (-n_h, n_h)
        if u < 0.0:
            u += n_h
        i0 = int(u)
        f = u - i0
        if i0 >= n_h:
            i0 -= n_h
        i1 = i0 + 1 if i0 + 1 < n_h else 0
        lo, hi = max(lo, f - 1.0), min(hi, f)
        a = amp[k]
        inv = 1.0 / a if a > 0.0 else 0.0
        for m in range(6):
            slope = tab[k, i1, m] - tab[k, i0, m]
            ws[WS_A + m, k] = a * (tab[k, i0, m] + f * slope)
            ws[WS_S + m, k] = a * slope
        for m in range(3):
            slope = tab[k, i1, 6 + m] - tab[k, i0, 6 + m]
            d = tab[k, i0, 6 + m] + f * slope
            sc[SC_D + m] += d
            sc[SC_DS + m] += slope
            ws[WS_N + m, k] = d * inv
            ws[WS_NS + m, k] = slope * inv
    sc[SC_REF], sc[SC_LO], sc[SC_HI] = shift, lo, hi


@njit(cache=True, inline="always", fastmath=FAST)
def _turn(zr, zi, er, ei, k, e):
    """Phasor k turned by exp(-j e) (6th-order series, |e| << 1), returned as (cos, sin) of its phase, and
    stored advanced by exp(j w_k dt) for the next step."""
    e2 = e * e
    cr = 1.0 - e2 * (0.5 - e2 * (1.0 / 24.0 - e2 / 720.0))
    ci = -e * (1.0 - e2 * (1.0 / 6.0 - e2 / 120.0))
    cs = zr[k] * cr - zi[k] * ci
    sn = zr[k] * ci + zi[k] * cr
    zr[k] = cs * er[k] - sn * ei[k]
    zi[k] = cs * ei[k] + sn * er[k]
    return cs, sn


@njit(cache=True, nogil=True, fastmath=FAST)
def _advance(ws, dx, dy, ds, out):
    """Turn every phasor for the ship's move (dx, dy), sum a_k Im(H_k z_k) into out[0:3], advance by dt.

    exp(-j k_k dxi), dxi = dx cos Psi_k + dy sin Psi_k, is a 6th-order series (|k dxi| << 1, error below
    1e-14 per step); wave_init resets the phasors exactly every block. H_k = (A_k - ds S_k) / a_k.
    """
    zr, zi, er, ei, kc, ks = ws[WS_ZR], ws[WS_ZI], ws[WS_ER], ws[WS_EI], ws[WS_KC], ws[WS_KS]
    a0, a1, a2, a3, a4, a5 = ws[WS_A], ws[WS_A + 1], ws[WS_A + 2], ws[WS_A + 3], ws[WS_A + 4], ws[WS_A + 5]
    s0, s1, s2, s3, s4, s5 = ws[WS_S], ws[WS_S + 1], ws[WS_S + 2], ws[WS_S + 3], ws[WS_S + 4], ws[WS_S + 5]
    w0 = w1 = w2 = 0.0
    for k in range(ws.shape[1]):
        cs, sn = _turn(zr, zi, er, ei, k, kc[k] * dx + ks[k] * dy)
        w0 += (a0[k] - ds * s0[k]) * sn + (a3[k] - ds * s3[k]) * cs
        w1 += (a1[k] - ds * s1[k]) * sn + (a4[k] - ds * s4[k]) * cs
        w2 += (a2[k] - ds * s2[k]) * sn + (a5[k] - ds * s5[k]) * cs
    out[0], out[1], out[2] = w0, w1, w2


@njit(cache=True, nogil=True, fastmath=FAST)
def _advance_newman(ws, amp, dx, dy, ds, out):
    """:func:`_advance` plus Newman's sums: out[3:9] = Re, Im of sum_j zeta_j D_j e^{j theta_j} (surge,
    sway, yaw), out[9:11] = Re, Im of sum_k zeta_k e^{j theta_k} (Newman 1974)."""
    zr, zi, er, ei, kc, ks = ws[WS_ZR], ws[WS_ZI], ws[WS_ER], ws[WS_EI], ws[WS_KC], ws[WS_KS]
    w0 = w1 = w2 = ar0 = ai0 = ar1 = ai1 = ar2 = ai2 = br = bi = 0.0
    for k in range(ws.shape[1]):
        cs, sn = _turn(zr, zi, er, ei, k, kc[k] * dx + ks[k] * dy)
        w0 += (ws[WS_A, k] - ds * ws[WS_S, k]) * sn + (ws[WS_A + 3, k] - ds * ws[WS_S + 3, k]) * cs
        w1 += (ws[WS_A + 1, k] - ds * ws[WS_S + 1, k]) * sn + (ws[WS_A + 4, k] - ds * ws[WS_S + 4, k]) * cs
        w2 += (ws[WS_A + 2, k] - ds * ws[WS_S + 2, k]) * sn + (ws[WS_A + 5, k] - ds * ws[WS_S + 5, k]) * cs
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
    out[0], out[1], out[2] = w0, w1, w2
    out[3], out[4], out[5], out[6], out[7], out[8] = ar0, ai0, ar1, ai1, ar2, ai2
    out[9], out[10] = br, bi


@njit(cache=True, nogil=True, inline="always")
def wave_step(tab, pos, amp, dh, newman, x, ws, sc, out, wf, drift):
    """Wave-frequency motion eta_WF (earth axes for x, y) and the wave drift (body) at t_k.

    eta_WF,i = sum_k zeta_k Im(H_ik(beta_k) exp(j theta_k)), theta_k = w_k t + phi_k - k_k (x cos Psi_k
    + y sin Psi_k), beta_k = Psi_k - psi (README physics); H and the drift are linear in beta on the
    wave field's periodic heading grid. The drift is the mean drift sum_k zeta_k^2 D_k, or with
    ``newman`` Newman's slowly varying drift Re[(sum_j zeta_j D_j e^{j theta_j})
    conj(sum_k zeta_k e^{j theta_k})] (Newman 1974). ``tab``, ``pos``, ``amp``, ``dh`` are the Plant's
    w_tab, w_pos, w_amp, w_dh; ``out`` is scratch of length 11.
    """
    for i in range(3):
        wf[i] = drift[i] = 0.0
    if ws.shape[1] == 0:
        return
    shift = (x[2] / dh) % tab.shape[1]
    ds = shift - sc[SC_REF]
    if not (sc[SC_LO] <= ds <= sc[SC_HI]):
        wave_refresh(tab, pos, amp, shift, ws, sc)
        ds = 0.0
    dx, dy = x[0] - sc[SC_X], x[1] - sc[SC_Y]
    sc[SC_X], sc[SC_Y] = x[0], x[1]
    if newman:
        _advance_newman(ws, amp, dx, dy, ds, out)
        for i in range(3):
            drift[i] = out[3 + 2 * i] * out[9] + out[4 + 2 * i] * out[10]
    else:
        _advance(ws, dx, dy, ds, out)
        for i in range(3):
            drift[i] = sc[SC_D + i] - ds * sc[SC_DS + i]
    c, s = np.cos(x[2]), np.sin(x[2])
    wf[0] = c * out[0] - s * out[1]
    wf[1] = s * out[0] + c * out[1]
    wf[2] = out[2]
