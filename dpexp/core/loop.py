"""The compiled closed loop (numba): one block of fixed-step RK4 steps of plant, environment, sensors
and control law; the layouts of its arrays are declared in dpexp.numerics.layout. dpexp.core.engine drives it;
dpexp.core.reference is the plain numpy implementation of the same loop that tests compare against.

One step (README physics): at t_k the environment's held parts (bias noise, wave drift, sensor sample)
are formed; the sensor chain (``sensors``: dpexp.physics.sensors) gives the measurement and the
filtered eta the law sees; then RK4 integrates eta, nu, the law's adaptive state and the loads' states
(the bias b, the fluid memory) together, the law seeing the held filtered eta and the true
low-frequency nu at every stage (the built-in loads, dpexp.physics.loads, in the order BUILTIN). With a
``continuous`` sensor chain the law sees the true state at every stage: a continuous closed loop.

Every array the loop touches is borrowed (dpexp.numerics.borrow), so no reference counting happens per step.
"""

from __future__ import annotations

import sys

import numpy as np
from numba import njit

from dpexp.control.nn import law  # @component law
from dpexp.core import stepping
from dpexp.core.stepping import accumulate, cos_sin, healthy, stage
from dpexp.numerics import angles
from dpexp.numerics import borrow as borrow_module
from dpexp.numerics import layout as layout_module
from dpexp.numerics.borrow import borrow
from dpexp.numerics.jitcache import key_caches
from dpexp.numerics.layout import (
    BUILTIN,
    ENV,
    HEADING,
    LOAD_INDEX,
    LOG,
    OBSERVER_INDEX,
    PLANT,
    SCRATCH,
    STATE,
    WAVE_SC,
    WAVE_SUMS,
    WORK,
    fixed_starts,
)
from dpexp.physics import kernels_waves
from dpexp.physics.kernels_waves import wave_init, wave_step
from dpexp.physics.loads import bias, crossflow, current, drift, memory, wind
from dpexp.physics.loads.bias import load as bias_load  # @builtin bias
from dpexp.physics.loads.crossflow import load as crossflow_load  # @builtin crossflow
from dpexp.physics.loads.current import load as current_load  # @builtin current
from dpexp.physics.loads.drift import load as drift_load  # @builtin drift
from dpexp.physics.loads.memory import load as memory_load  # @builtin memory
from dpexp.physics.loads.wind import load as wind_load  # @builtin wind
from dpexp.physics.sensors import sensor  # @component sensor

LAW_HOME, SENSOR_HOME = law.__module__, sensor.__module__  # their homes (the wiring may replace them)
# Named offsets (compile-time constants) of the layouts the loop reads (dpexp.numerics.layout).
P_MINV, P_D, P_VC = PLANT.offsets("Minv", "D", "v_c")
W_TAU, W_D, W_F, W_ENV, W_LOADS = SCRATCH.offsets("tau", "d", "force", "env", "loads")
W_APPLIED = W_TAU  # the force the actuators apply: tau itself with the ideal stage (the wiring may move it)
W_BIAS, W_DRIFT, W_WIND, W_CUR, W_XFLOW, W_MEM = SCRATCH.offsets(*BUILTIN.names)
E_NUC, E_WB, E_DRIFT = ENV.offsets("nu_c", "w_b", "drift")
ENV_SIZE = ENV.size()
X_ETA, X_NU, X_LAW = STATE.offsets("eta", "nu", "law")
L_ETA, L_NU, L_MEAS, L_TAU, L_DIST = LOG.offsets("eta", "nu", "eta_measured", "tau", "disturbance")
L_ETAC, L_NUC, L_LAW = LOG.offsets("controller/eta", "controller/nu", "law")
L_BIAS, L_DRIFT, L_WIND, L_CUR, L_XFLOW = LOG.offsets(
    *(f"disturbance_parts/{part}" for part in ("bias", "drift", "wind", "current", "crossflow")))
L_WF = LOG.offset("eta_wf")
# Rows of the per-run workspace (dpexp.core.engine.workspace; layout WORK).
R_K1, R_K2, R_K3, R_K4, R_XS = WORK.offsets("k1", "k2", "k3", "k4", "stage")
R_W, R_LW, R_DW, R_BW, R_AW = WORK.offsets("scratch", "law_work", "load_work", "builtin_work",
                                           "actuator_work")
R_ETAC, R_MEAS, R_WF, R_CS, R_WOUT = WORK.offsets("eta_c", "meas", "eta_wf", "heading_c", "wave_sums")
R_SW, R_NOISE = WORK.offsets("sensor_work", "noise")
R_SC, R_CS0, R_OW, R_CY = WORK.offsets("wave_sc", "heading0", "observer_work", "heading_y")
H_COS, H_SIN, H_PSI = HEADING.offsets("cos", "sin", "psi")
# The columns of a loads' index (the built-in loads', and the extra loads' that dpexp.core.wiring calls).
I_P0, I_P1, I_X0, I_X1, I_W0, I_W1 = LOAD_INDEX.offsets("p0", "p1", "x0", "x1", "w0", "w1")
# The observer's index (read by the code dpexp.core.wiring adds for an observer).
O_BASE, O_SIZE, O_ETA, O_NU, O_POS, O_VEL, O_LOG = OBSERVER_INDEX.offsets(*OBSERVER_INDEX.names)
WAVE_SUMS_SIZE, WAVE_SC_SIZE, HEADING_SIZE = WAVE_SUMS.size(), WAVE_SC.size(), HEADING.size()
STATUS_OK, STATUS_DIVERGED = 0, 1
# Where each built-in load's parameters, state and work start in theirs (BUILTIN order, the index's p0, x0,
# w0): compile-time constants, as all but the last (the fluid memory, to the vectors' ends) are fixed-size.
BUILTIN_MODULES = (bias, drift, wind, current, crossflow, memory)
PB_BIAS, PB_DRIFT, PB_WIND, PB_CUR, PB_XFLOW, PB_MEM = PB = fixed_starts(BUILTIN_MODULES, "PARAMS")
XB_BIAS, XB_DRIFT, XB_WIND, XB_CUR, XB_XFLOW, XB_MEM = XB = fixed_starts(BUILTIN_MODULES, "STATE")
WB_BIAS, WB_DRIFT, WB_WIND, WB_CUR, WB_XFLOW, WB_MEM = WB = fixed_starts(BUILTIN_MODULES, "WORK")


@njit(cache=True, inline="always")
def _rhs(x, dx, lv, w, eta_c, cs_c, sampled, pp, lp, eta_d, bd, x_end, cs0, ld, ad, od):
    """Closed-loop x_dot into ``dx``.

    ``w`` is scratch (layout SCRATCH): after the call it holds tau and the load parts. ``x``, ``dx``:
    layout STATE; ``lv`` = (x's law state, dx's law state, x's nu, tau in w, the law's work vector):
    views made once per block; ``bd`` = (the built-in loads' parameters, work vector), their states
    after the law's up to ``x_end``; ``ld`` = (the extra loads' parameters, index (LOAD_INDEX), work
    vector), their states from ``x_end``; ``ad`` = (the actuator stage's parameters, state size, work
    vector); ``od`` = (the observer's parameters, index (OBSERVER_INDEX), work vector, the held
    measurement, its HEADING, the logged work entries): unused without one.
    ``cs_c`` holds cos, sin of the held eta_c[2] (sampled sensors; layout HEADING); without them the law
    sees x itself. ``cs0`` = cos, sin of psi at the step's start and that psi (:func:`cos_sin`).
    """
    x_law, dx_law, nu, tau, law_work = lv
    u, v, r = x[X_NU], x[X_NU + 1], x[X_NU + 2]
    c, s = cos_sin(x[X_ETA + 2], cs0)
    cc, sc = cs_c[H_COS], cs_c[H_SIN]
    if not sampled:
        for i in range(3):
            eta_c[i] = x[X_ETA + i]
        cc, sc = c, s
    law(lp, x_law, dx_law, law_work, eta_c, nu, cc, sc, eta_d, tau)  # @component feed
    # @component actuator (dpexp.core.wiring calls a stage other than ideal here)
    # @component observer (dpexp.core.wiring calls an observer here, on the applied force)
    _builtin_loads(x, dx, w, c, s, pp, bd, X_LAW + x_law.shape[0], x_end)
    # @component loads (dpexp.core.wiring calls the extra loads here)
    dx[X_ETA] = c * u - s * v
    dx[X_ETA + 1] = s * u + c * v
    dx[X_ETA + 2] = r
    for i in range(3):  # the force sum: the fluid memory's force acts beside d
        Di = P_D + 3 * i
        w[W_F + i] = w[W_APPLIED + i] + w[W_D + i] - (pp[Di] * u + pp[Di + 1] * v + pp[Di + 2] * r) \
            + w[W_MEM + i]
    for i in range(3):
        Mi = P_MINV + 3 * i
        dx[X_NU + i] = pp[Mi] * w[W_F] + pp[Mi + 1] * w[W_F + 1] + pp[Mi + 2] * w[W_F + 2]


@njit(cache=True, inline="always")
def _builtin_loads(x, dx, w, c, s, pp, bd, base, end):
    """The built-in loads in BUILTIN order on their slices (PB_, WB_, XB_) of ``bd`` = (parameters, work)
    and of the states x[base:end], each force into its SCRATCH field; first ENV's nu_c (``pp``'s v_c turned
    by psi), last d = bias + drift + wind + current + cross-flow (not the fluid memory's force)."""
    bp, bw = bd
    eta, nu, env = x[X_ETA:X_ETA + 3], x[X_NU:X_NU + 3], w[W_ENV:W_ENV + ENV_SIZE]
    xb, db = x[base:end], dx[base:end]
    env[E_NUC] = c * pp[P_VC] + s * pp[P_VC + 1]
    env[E_NUC + 1] = -s * pp[P_VC] + c * pp[P_VC + 1]
    env[E_NUC + 2] = 0.0
    bias_load(bp[PB_BIAS:PB_DRIFT], xb[XB_BIAS:XB_DRIFT], db[XB_BIAS:XB_DRIFT], bw[WB_BIAS:WB_DRIFT], eta, nu,
              c, s, env, w[W_BIAS:W_BIAS + 3])
    drift_load(bp[PB_DRIFT:PB_WIND], xb[XB_DRIFT:XB_WIND], db[XB_DRIFT:XB_WIND], bw[WB_DRIFT:WB_WIND], eta,
               nu, c, s, env, w[W_DRIFT:W_DRIFT + 3])
    wind_load(bp[PB_WIND:PB_CUR], xb[XB_WIND:XB_CUR], db[XB_WIND:XB_CUR], bw[WB_WIND:WB_CUR], eta, nu, c, s,
              env, w[W_WIND:W_WIND + 3])
    current_load(bp[PB_CUR:PB_XFLOW], xb[XB_CUR:XB_XFLOW], db[XB_CUR:XB_XFLOW], bw[WB_CUR:WB_XFLOW], eta, nu,
                 c, s, env, w[W_CUR:W_CUR + 3])
    crossflow_load(bp[PB_XFLOW:PB_MEM], xb[XB_XFLOW:XB_MEM], db[XB_XFLOW:XB_MEM], bw[WB_XFLOW:WB_MEM], eta,
                   nu, c, s, env, w[W_XFLOW:W_XFLOW + 3])
    memory_load(bp[PB_MEM:], xb[XB_MEM:], db[XB_MEM:], bw[WB_MEM:], eta, nu, c, s, env, w[W_MEM:W_MEM + 3])
    for i in range(3):
        w[W_D + i] = w[W_BIAS + i] + w[W_DRIFT + i] + w[W_WIND + i] + w[W_CUR + i] + w[W_XFLOW + i]


@njit(cache=True, nogil=True, fastmath={"reassoc", "contract"})
def run_block(k0, k1, n_steps, log_every, row0, dt, x, z, acc, noise_s, noise_b, log, log_state, work,
              wstate, wphase, plant, sens, lp, wlog, loads, act, obs, eta_d, band, max_pos, max_vel):
    """Advance steps k0..k1-1 (and log t_{n_steps} when k1 == n_steps); returns (status, steps done).

    The kernel loop: longer than other functions by design, so one step reads top to bottom (sense, the
    right-hand side at the four RK4 stages, log, accumulate, update, health check). The stages share one
    call of the inlined right-hand side, so its code (the law's, the loads') is compiled once, not four
    times.

    Sample k // log_every goes to row k // log_every - ``row0`` of ``log``/``log_state``: the whole run's
    log with ``row0`` = 0, or a buffer of one block's samples (dpexp.core.engine's streamed runs).

    ``x`` (state, layout STATE), ``z`` (the sensor chain's discrete state), ``acc`` (ACC) and the workspaces
    ``work`` (rows WORK) and ``wstate``, ``wphase`` (the wave state: rows WAVE_ROWS, PHASORS) are updated
    in place; noise rows are the block's standard normal draws; ``log`` (columns LOG, its tail the law's
    work entries ``wlog``) and ``log_state`` (the law's state, whose width gives its size) are the run's
    preallocated logs; ``sens`` = (the sensor chain's parameters, whether the law sees its held output
    (False: a continuous loop)); ``lp`` is the law's parameter vector; ``loads`` = (parameters, index (rows
    LOAD_INDEX), logged work entries) of the extra loads (empty without), ``act`` = (parameters, logged
    work entries, [state size]) of the actuator stage, ``obs`` = (parameters, index (OBSERVER_INDEX),
    logged work entries) of the observer (empty without). Every array is the caller's, so the loop
    works on borrowed views (dpexp.numerics.borrow).
    """
    x, z, acc, noise_s, noise_b = borrow(x), borrow(z), borrow(acc), borrow(noise_s), borrow(noise_b)
    log, log_state, v, ws, wz = borrow(log), borrow(log_state), borrow(work), borrow(wstate), borrow(wphase)
    lp, wlog, eta_d, band = borrow(lp), borrow(wlog), borrow(eta_d), borrow(band)
    ld, ad = (borrow(loads[0]), borrow(loads[1]), v[R_DW]), (borrow(act[0]), borrow(act[2]), v[R_AW])
    dlog, alog = borrow(loads[2]), borrow(act[1])
    od = (borrow(obs[0]), borrow(obs[1]), v[R_OW], v[R_MEAS, :3], v[R_CY, :HEADING_SIZE], borrow(obs[2]))
    pp = borrow(plant.pp)
    bd = (borrow(plant.loads_p), v[R_BW])
    wv = (borrow(plant.w_tab), borrow(plant.w_pos), borrow(plant.w_amp))
    sp, sampled = borrow(sens[0]), sens[1]
    n, n_law = x.shape[0], log_state.shape[1]
    k1_, k2_, k3_, k4_, xs = v[R_K1, :n], v[R_K2, :n], v[R_K3, :n], v[R_K4, :n], v[R_XS, :n]
    w, eta_c, cs_c, lw = v[R_W], v[R_ETAC, :3], v[R_CS, :HEADING_SIZE], v[R_LW]
    sc, empty, cs0 = v[R_SC, :WAVE_SC_SIZE], v[R_SC, :0], v[R_CS0, :HEADING_SIZE]
    law_end, tau = X_LAW + n_law, w[W_TAU:W_TAU + 3]
    x_law, xs_law, x_nu, xs_nu = x[X_LAW:law_end], xs[X_LAW:law_end], x[X_NU:X_NU + 3], xs[X_NU:X_NU + 3]
    ks = (k1_, k2_, k3_, k4_)  # the RK4 stages' slopes, and their law views (see _rhs)
    lvs = ((x_law, k1_[X_LAW:law_end], x_nu, tau, lw), (xs_law, k2_[X_LAW:law_end], xs_nu, tau, lw),
           (xs_law, k3_[X_LAW:law_end], xs_nu, tau, lw), (xs_law, k4_[X_LAW:law_end], xs_nu, tau, lw))
    hs, x_end = (0.5 * dt, 0.5 * dt, dt), law_end + plant.loads_i[-1, I_X1]  # x_end: built-in states' end
    wave_init(plant, x, k0 * dt, dt, ws, wz, sc)
    sq = 1.0 / np.sqrt(dt)  # white noise of unit intensity, held over the step
    last = k1 + 1 if k1 == n_steps else k1
    for k in range(k0, last):
        _sense(k - k0, x, v, ws, wz, sc, wv, plant.w_dh, plant.w_newman, sp, z, sampled, noise_s, noise_b,
               sq)
        logging = k % log_every == 0
        row = log[k // log_every - row0] if logging else empty
        for st in range(4):  # one right-hand side in the code for all four stages: compiled once
            if st > 0:  # stages 2-4 at x + h k of the stage before
                stage(x, ks[st - 1], hs[st - 1], xs)
            _rhs(xs if st > 0 else x, ks[st], lvs[st], w, eta_c, cs_c, sampled, pp, lp, eta_d, bd, x_end, cs0,
                 ld, ad, od)
            if st == 0:
                if logging:
                    _log_state(row, log_state[k // log_every - row0], x, v, w, lw, wlog, ld, dlog, ad, alog,
                               od)
                if k == n_steps:
                    break
                accumulate(acc, x, w, eta_d, band, k * dt, dt)
        if k == n_steps:
            break
        for i in range(n):
            x[i] += dt / 6.0 * (k1_[i] + 2.0 * k2_[i] + 2.0 * k3_[i] + k4_[i])
        if not healthy(x, max_pos, max_vel):
            return STATUS_DIVERGED, k + 1
    return STATUS_OK, last


@njit(cache=True, nogil=True)
def run_points(k0, k1, n_steps, log_every, row0, dt, points, noise_s, noise_b, noise_of, active, status, done,
               max_pos, max_vel):
    """Advance steps k0..k1-1 of every active point of a lockstep batch (dpexp.core.batch): each one
    through :func:`run_block`, the single run's own compiled code, so a point's numbers are the single
    run's bit for bit. A point that diverges is marked inactive (``status``, ``done``: per point) and
    skipped in the later blocks.

    ``points`` is a typed list of each point's arguments of :func:`run_block` (x, z, acc, log,
    log_state, work, wstate, wphase, plant, sens, lp, wlog, loads, act, obs, eta_d, band); ``noise_s``,
    ``noise_b`` (U, steps, 3) are the block's draws of the batch's distinct seeds, ``noise_of`` each
    point's row in them.
    """
    for p in range(len(points)):
        if not active[p]:
            continue
        x, z, acc, log, log_state, work, wstate, wphase, plant, sens, lp, wlog, loads, act, obs, eta_d, \
            band = points[p]
        u = noise_of[p]
        status[p], done[p] = run_block(k0, k1, n_steps, log_every, row0, dt, x, z, acc, noise_s[u],
                                       noise_b[u], log, log_state, work, wstate, wphase, plant, sens, lp,
                                       wlog, loads, act, obs, eta_d, band, max_pos, max_vel)
        if status[p] != STATUS_OK:
            active[p] = False


@njit(cache=True, inline="always")
def _sense(j, x, v, ws, wz, sc, wv, dh, newman, sp, z, sampled, noise_s, noise_b, sq):
    """The held parts of step j of the block into rows of ``v``: wave motion, the sensor chain's
    measurement and filtered eta_c (parameters ``sp``, state ``z``; with cos, sin of eta_c), and into the
    loads' ENV the drift and w_b = noise / sqrt(dt) (``sq`` = 1/sqrt(dt))."""
    meas, wf, eta_c, noise = v[R_MEAS, :3], v[R_WF, :3], v[R_ETAC, :3], v[R_NOISE, :3]
    env = v[R_W, W_ENV:W_ENV + ENV_SIZE]
    psi = x[X_ETA + 2]
    c, s = np.cos(psi), np.sin(psi)
    v[R_CS0, H_COS], v[R_CS0, H_SIN], v[R_CS0, H_PSI] = c, s, psi
    tab, pos, amp = wv
    wave_step(tab, pos, amp, dh, newman, x, c, s, ws, wz, sc, v[R_WOUT, :WAVE_SUMS_SIZE], wf,
              env[E_DRIFT:E_DRIFT + 3])
    sample = j < noise_s.shape[0]
    for i in range(3):
        noise[i] = noise_s[j, i] if sample else 0.0
        env[E_WB + i] = noise_b[j, i] * sq if sample else 0.0
    sensor(sp, z, v[R_SW], x[X_ETA:X_ETA + 3], wf, noise, meas, eta_c)
    if sampled:
        v[R_CS, H_COS], v[R_CS, H_SIN] = np.cos(eta_c[2]), np.sin(eta_c[2])
    # @component observer-sense (dpexp.core.wiring: cos, sin of the measured heading, for an observer)


@njit(cache=True, inline="always")
def _log_state(row, state_row, x, v, w, lw, wlog, ld, dlog, ad, alog, od):
    """One log sample (``w`` as the first RK4 stage left it): the state, the measurement, what the law
    saw, tau, the loads, the law's logged work entries (``wlog``), the extra loads' forces and logged work
    (``dlog``), the applied force and the stage's logged work (``alog``; none for ideal), the observer's
    (``od``; none without) and the law's state (``ld``, ``ad``, ``od`` as in :func:`_rhs`)."""
    for i in range(3):
        row[L_ETA + i] = x[X_ETA + i]
        row[L_NU + i] = x[X_NU + i]
        row[L_MEAS + i] = v[R_MEAS, i]
        row[L_WF + i] = v[R_WF, i]
        row[L_ETAC + i] = v[R_ETAC, i]
        row[L_NUC + i] = x[X_NU + i]
        row[L_TAU + i] = w[W_TAU + i]
        row[L_DIST + i] = w[W_D + i]
        row[L_BIAS + i] = w[W_BIAS + i]
        row[L_DRIFT + i] = w[W_DRIFT + i]
        row[L_WIND + i] = w[W_WIND + i]
        row[L_CUR + i] = w[W_CUR + i]
        row[L_XFLOW + i] = w[W_XFLOW + i]
    n = wlog.shape[0]
    for i in range(n):
        row[L_LAW + i] = lw[wlog[i]]
    for i in range(3 * ld[1].shape[0]):
        row[L_LAW + n + i] = w[W_LOADS + i]
    n += 3 * ld[1].shape[0]
    for i in range(dlog.shape[0]):
        row[L_LAW + n + i] = ld[2][dlog[i]]
    if W_APPLIED != W_TAU:  # a compile-time constant: a stage other than ideal
        n += dlog.shape[0]
        for i in range(3):
            row[L_LAW + n + i] = w[W_APPLIED + i]
        for i in range(alog.shape[0]):
            row[L_LAW + n + 3 + i] = ad[2][alog[i]]
    # @component observer-log (dpexp.core.wiring logs an observer here)
    for i in range(state_row.shape[0]):
        state_row[i] = x[X_LAW + i]


EXTRA_MODULES: tuple = ()  # the extra loads' modules (dpexp.core.wiring): none in this module
# @component definitions (dpexp.core.wiring defines the extra loads' calls here)


# run_block inlines kernels from other files and every kernel reads dpexp.numerics.layout: the numba cache of
# each compiled function here is keyed on all these sources (dpexp.numerics.jitcache).
KERNEL_MODULES = (sys.modules[__name__], sys.modules[LAW_HOME], sys.modules[SENSOR_HOME], stepping,
                  *BUILTIN_MODULES, kernels_waves, angles, borrow_module, layout_module, *EXTRA_MODULES)
CACHE_KEYED = key_caches(sys.modules[__name__], KERNEL_MODULES)
