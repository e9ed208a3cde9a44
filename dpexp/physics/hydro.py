"""Hydrodynamic database: MSS vessel-file importer, data-defect correction, RAO and drift lookup.

Conventions found in the MSS files (supply.mat from ShipX/Veres, semisub.mat from WAMIT; MSS commit 736a3d1):

- ``vessel.headings`` (rad) are 0:10:350 deg and give the direction the waves travel *to*, relative to the bow
  (x axis): 0 = following sea, 90 deg = waves travelling to starboard (coming from port), 180 deg = head sea
  (MSS ``read_veres_TF.m``: "the MSS standard is relative to the stern"; the drift tables agree: Y(90 deg) > 0
  and, for the supply ship, X(180 deg) < 0 at every frequency).
- ``motionRAO.amp{i}`` is m/m for DOF 1-3 and **rad/m** for DOF 4-6 (pitch tends to k = w^2/g at long
  waves); ``motionRAO.phase{i}`` is rad, unwrapped along frequency on the 0-180 deg half. The complex RAO is
  H = amp exp(1j phase), so that eta_i = zeta |H| sin(w t + phi + angle(H)) (Fossen 2021, ch. 10).
- ``driftfrc.amp{1..3}`` is N/m^2, N/m^2, N m/m^2 (force per squared wave amplitude, ``read_veres_WD.m``).
- Tables are (freq, heading, speed); only the zero-speed slice is used. ``vessel.A``/``B`` live on
  ``vessel.freqs`` (supply 0.105-3.14 rad/s, 36 values; semisub 0, 0.063-1.40 and 10 rad/s ("infinity"),
  31 values), the RAO and drift tables on ``motionRAO.w`` (supply: the same 36 values; semisub: 29 values,
  without 0 and 10 rad/s). ``driftfrc.w`` of supply.mat is the same grid rounded to single precision.

Data defects (port/starboard symmetry X(-b) = X(b), Y(-b) = -Y(b), N(-b) = -N(b)): MSS builds 190-350 deg
from 10-170 deg. supply.mat mirrors the yaw drift like heave (N(-b) = +N(b); ``read_veres_WD.m`` tests the
6-DOF index 3 on the 3-DOF yaw table); semisub.mat copies 10-170 deg to 190-350 deg without reversing the
heading order (X, Y, N). :func:`correct_tables` rebuilds 190-350 deg from 10-170 deg by the symmetry rule.
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import numpy as np

from dpexp.physics.hydro_db import DOF3, HydroDB
from dpexp.physics.hydro_db import FluidMemory as FluidMemory  # re-exported: hydro is its home
from dpexp.physics.mss_file import HydroFileError, abc_sibling, read_abc, read_vessel

SIGNS = (1.0, -1.0, -1.0)  # port/starboard parity of surge, sway, yaw
KEYS = {"drift": ("drift_X", "drift_Y", "drift_N"), "rao": ("rao_surge", "rao_sway", "rao_yaw")}
TWO_PI = 2.0 * np.pi
_SNAP = 1e-9  # rad: headings this close to a grid heading count as on it


PathLike = str | os.PathLike


def load_mss(path: PathLike, abc_path: PathLike | None = None, correct: bool = True) -> HydroDB:
    """Load an MSS vessel file (``vessel`` struct, Fossen 2021, ch. 5 and 10) into a :class:`HydroDB`.

    Parameters
    ----------
    path : MSS vessel .mat file (e.g. supply.mat, semisub.mat).
    abc_path : fluid-memory file; default the sibling ``<stem>ABC.mat`` if it exists, else no fluid memory.
    correct : apply :func:`correct_tables` (port/starboard symmetry of the drift and RAO tables).

    Raises
    ------
    HydroFileError
        (a ValueError) with one line naming the file and the field: unreadable, not an MSS file, a
        table with NaN or inf, shapes that do not match, grids that do not increase.
    """
    path = Path(os.path.abspath(path))
    db = read_vessel(path)
    if abc_path is None and abc_sibling(path).exists():
        abc_path = abc_sibling(path)
    if abc_path is not None:
        try:
            db = dataclasses.replace(db, fluid_memory=read_abc(Path(abc_path)))
        except HydroFileError as err:
            raise HydroFileError(f"{err} (the fluid-memory fit read with {path.name}; repair or remove it)"
                                 ) from None
    try:
        return correct_tables(db) if correct else db
    except ValueError as err:
        raise HydroFileError(f"{path}: vessel.headings: {err}") from None


def _mirror_index(headings: np.ndarray) -> np.ndarray:
    """Index of heading -b for every table heading b (the grid must be mirror symmetric)."""
    d = np.angle(np.exp(1j * (headings[None, :] + headings[:, None])))
    idx = np.argmin(np.abs(d), axis=1)
    if np.abs(d[np.arange(headings.size), idx]).max() > 1e-6:
        raise ValueError("heading grid is not symmetric about 0")
    return idx


def _rel(diff: np.ndarray, ref: np.ndarray) -> float:
    scale = np.abs(ref).max()
    return float(np.abs(diff).max() / scale) if scale > 0 and diff.size else 0.0


def symmetry_residual(db: HydroDB, include_centre: bool = True) -> dict[str, float]:
    """Max relative port/starboard residual max|T(b) - s T(-b)| / max|T| of each table.

    s = +1 (surge), -1 (sway, yaw); keys ``drift_X, drift_Y, drift_N, rao_surge, rao_sway, rao_yaw``.
    ``include_centre=False`` leaves out 0 and 180 deg, where sway/yaw must vanish (there the MSS files carry
    rounding noise of 1e-8 to 2e-6 relative).
    """
    mir = _mirror_index(db.headings)
    cols = np.arange(mir.size) if include_centre else np.flatnonzero(mir != np.arange(mir.size))
    out = {}
    for table, keys in KEYS.items():
        T = getattr(db, table)
        for k, key in enumerate(keys):
            out[key] = _rel(T[k][:, cols] - SIGNS[k] * T[k][:, mir[cols]], T[k])
    return out


def diagnose_tables(db: HydroDB, tol: float = 1e-6) -> dict[str, str]:
    """Classify each table's port half (190-350 deg) against its starboard half (10-170 deg).

    Returns per key of :func:`symmetry_residual` one of ``"ok"`` (mirrors by the symmetry rule),
    ``"wrong_sign_mirror"`` (T(-b) = -s T(b), supply.mat yaw drift), ``"copied_unreversed"``
    (T(180 + b) = +-T(b), semisub.mat drift) or ``"asymmetric"``.
    """
    h, mir = np.mod(db.headings, TWO_PI), _mirror_index(db.headings)
    stb = np.flatnonzero((h > _SNAP) & (h < np.pi - _SNAP))
    shift = np.array([np.argmin(np.abs(np.angle(np.exp(1j * (h - h[i] - np.pi))))) for i in stb])
    out = {}
    for table, keys in KEYS.items():
        T = getattr(db, table)
        for k, key in enumerate(keys):
            s, port = SIGNS[k], T[k][:, mir[stb]]
            tests = {"ok": _rel(port - s * T[k][:, stb], T[k]),
                     "wrong_sign_mirror": _rel(port + s * T[k][:, stb], T[k]),
                     "copied_unreversed": min(_rel(T[k][:, shift] - c * T[k][:, stb], T[k]) for c in (1, -1))}
            best = min(tests, key=tests.get)
            out[key] = best if tests[best] < tol else "asymmetric"
    return out


def correct_tables(db: HydroDB) -> HydroDB:
    """Rebuild the port half (180-360 deg) of the drift and RAO tables from the starboard half (0-180 deg).

    T(-b) = s T(b) with s = +1 for surge, -1 for sway and yaw; sway/yaw at 0 and 180 deg are set to 0. The
    starboard half is what ShipX (supply.mat) and WAMIT (semisub.mat) computed; MSS generated the port half.
    This fixes the yaw drift of supply.mat and the X, Y, N drift of semisub.mat (see
    :func:`diagnose_tables`); the RAO tables change only by rounding. ``rao_phase`` is left as stored.
    """
    h, mir = np.mod(db.headings, TWO_PI), _mirror_index(db.headings)
    port = np.flatnonzero((h > np.pi + _SNAP) & (h < TWO_PI - _SNAP))
    centre = np.flatnonzero(mir == np.arange(h.size))
    new = {}
    for table in KEYS:
        T = getattr(db, table).copy()
        for k, s in enumerate(SIGNS):
            T[k][:, port] = s * T[k][:, mir[port]]
            if s < 0:
                T[k][:, centre] = 0.0
        new[table] = T
    return dataclasses.replace(db, corrected=True, **new)


def lf_matrices(db: HydroDB, mass: str = "lf", damping: str = "lf") -> tuple[np.ndarray, np.ndarray]:
    """3x3 surge/sway/yaw mass and damping of the low-frequency model (Fossen 2021, ch. 6, DP model).

    ``mass="lf"``: MRB + A(w_min) (table index argmin(freqs): supply 0.105 rad/s, semisub 0 rad/s = A(0));
    ``"dp_block"``: MRB + A(w_max) (argmax(freqs): supply 3.14 rad/s, as MSS's DP block; semisub 10 rad/s =
    A(inf)). ``damping="lf"``: B(w_min) + Bv, ``"dp_block"``: B(w_max) + Bv, with Bv = ``vessel.Bv(:,:,1)``.
    Sources: ``vessel.MRB``, ``vessel.A``, ``vessel.B``, ``vessel.Bv``, ``vessel.freqs``.
    """
    index = {"lf": int(np.argmin(db.freqs)), "dp_block": int(np.argmax(db.freqs))}
    if mass not in index or damping not in index:
        raise ValueError(f"mass and damping must be one of {sorted(index)}, got {mass!r}, {damping!r}")
    ix = np.ix_(DOF3, DOF3)
    M = db.MRB[ix] + db.A[:, :, index[mass]][ix]
    D = db.B[:, :, index[damping]][ix] + db.Bv[ix]
    return M, D


def _freq_weights(grid: np.ndarray, omega: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Index j, weight g of linear interpolation (values held outside the grid) and mask omega <= grid[-1]."""
    j = np.clip(np.searchsorted(grid, omega, side="right") - 1, 0, grid.size - 2)
    g = np.clip((omega - grid[j]) / (grid[j + 1] - grid[j]), 0.0, 1.0)
    return j, g, omega <= grid[-1]


def _heading_weights(h: np.ndarray, beta: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Indices i0, i1 and weight f on the periodic heading grid h (rad, ascending, spanning < 2 pi)."""
    ext = np.append(h - h[0], TWO_PI)
    b = np.mod(beta - h[0], TWO_PI)
    i = np.clip(np.searchsorted(ext, b, side="right") - 1, 0, h.size - 1)
    step = ext[i + 1] - ext[i]
    f = (b - ext[i]) / step
    snap = f > 1.0 - _SNAP / step  # on a grid heading up to rounding: take it exactly
    i, f = np.where(snap, i + 1, i), np.where(snap | (f < _SNAP / step), 0.0, f)
    return i % h.size, (i + 1) % h.size, f


def _bilinear(T: np.ndarray, j: np.ndarray, g: np.ndarray, i0: np.ndarray, i1: np.ndarray,
              f: np.ndarray) -> np.ndarray:
    """Bilinear value of T (3, Nw, Nh) at frequency weights (j, g) and heading weights (i0, i1, f)."""
    lo = (1 - f) * T[:, j, i0] + f * T[:, j, i1]
    hi = (1 - f) * T[:, j + 1, i0] + f * T[:, j + 1, i1]
    return (1 - g) * lo + g * hi


def _inputs(omega: np.ndarray, beta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    o, b = np.broadcast_arrays(np.asarray(omega, dtype=float), np.asarray(beta, dtype=float))
    return o.ravel(), b.ravel()


def rao_at(db: HydroDB, omega: np.ndarray, beta: np.ndarray, method: str = "complex") -> np.ndarray:
    """Complex surge/sway/yaw motion RAOs (3, K) of K wave components (Fossen 2021, ch. 10).

    Parameters
    ----------
    omega : (K,) wave frequencies, rad/s; linear in frequency, the first table value held below
        ``wave_grid[0]``, zero above ``wave_grid[-1]`` (MSS's Simulink block ramps its tables to zero there).
    beta : (K,) relative wave headings beta = Psi_wave - psi, rad, any real value (0 = following sea).
    method : ``"complex"`` interpolates Re and Im linearly on the periodic 0-360 deg table (as MSS's
        waveMotionRAO.m); ``"mss"`` interpolates amplitude and the stored unwrapped phase separately at
        |wrap(beta)| on the 0-180 deg half, sway and yaw times sign(wrap(beta)), as MSS's Simulink block.
    """
    o, b = _inputs(omega, beta)
    j, g, inside = _freq_weights(db.wave_grid, o)
    if method == "complex":
        H = _bilinear(db.rao, j, g, *_heading_weights(db.headings, b))
    elif method == "mss":
        half = np.flatnonzero(db.headings <= np.pi + _SNAP)
        hs = db.headings[half]
        phase = np.unwrap(np.angle(db.rao), axis=1) if db.rao_phase is None else db.rao_phase
        wrapped = np.mod(b + np.pi, TWO_PI) - np.pi
        i = np.clip(np.searchsorted(hs, np.abs(wrapped), side="right") - 1, 0, hs.size - 2)
        f = np.clip((np.abs(wrapped) - hs[i]) / (hs[i + 1] - hs[i]), 0.0, 1.0)
        amp = _bilinear(np.abs(db.rao[:, :, half]), j, g, i, i + 1, f)
        H = amp * np.exp(1j * _bilinear(phase[:, :, half], j, g, i, i + 1, f))
        H[1:] *= np.where(wrapped < 0, -1.0, 1.0)
    else:
        raise ValueError(f"method must be 'complex' or 'mss', got {method!r}")
    return np.where(inside, H, 0.0)


def drift_at(db: HydroDB, omega: np.ndarray, beta: np.ndarray, method: str = "interp", *,
             above: str = "hold") -> np.ndarray:
    """Mean drift coefficients (3, K) from ``driftfrc.amp``: N/m^2, N/m^2, N m/m^2, so that
    tau_i = sum_k zeta_k^2 D_ik (Fossen 2021, ch. 10, mean wave drift).

    Linear in frequency, the first value held below ``wave_grid[0]``; above ``wave_grid[-1]`` the last value
    is held (``above="hold"``: the short-wave drift limit is not zero; this gives the expected expected drift
    for the semisub, whose table ends at 1.40 rad/s) or zero (``above="zero"``). ``method``: ``"interp"``
    linear in heading on the periodic grid; ``"mss_floor"`` floors each relative heading to the grid heading
    below (MSS's DP block; its vessel-heading blend is the caller's business).
    """
    o, b = _inputs(omega, beta)
    j, g, inside = _freq_weights(db.wave_grid, o)
    i0, i1, f = _heading_weights(db.headings, b)
    if method not in ("interp", "mss_floor") or above not in ("hold", "zero"):
        raise ValueError(f"method 'interp'/'mss_floor', above 'hold'/'zero', got {method!r}, {above!r}")
    D = _bilinear(db.drift, j, g, i0, i1, np.zeros_like(f) if method == "mss_floor" else f)
    return D if above == "hold" else np.where(inside, D, 0.0)
