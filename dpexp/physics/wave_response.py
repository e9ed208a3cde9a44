"""Built-in approximate wave response and mean drift of a ship, for runs without MSS tables.

Two closed-form models sized only from Lpp, B and T (orders of magnitude, not a substitute for a
panel code; see the comparison with the MSS supply ship in ``tests/test_waves.py``):

* Motion RAOs (surge, sway, yaw): Froude-Krylov force and moment on a box L x B x T in deep water,
  divided by the inertia of the box's displaced water, -F_FK / (w^2 rho L B T) (and the box's yaw
  inertia rho L B T (L^2 + B^2) / 12). This is the long-wave (G. I. Taylor) approximation in which
  diffraction and added mass are taken equal, so that the hull moves like the displaced water: the RAO
  tends to cos(beta), sin(beta) in long waves (Faltinsen 1990, sec. 3.2 and 3.4; Newman 1977, sec. 4.17).
  Complex amplitudes refer to the elevation Re(zeta e^{i theta}) (see ``waves.wave_frequency_motion``).
* Mean drift: the short-wave asymptote of a vertical wall, 0.5 rho g zeta^2 sin^2(alpha) per unit length
  of the illuminated waterline, integrated over a ship-shaped waterline (Faltinsen 1990, sec. 5.3,
  short-wave mean drift), times the reflection coefficient R^2 of a fixed surface-piercing barrier of
  draft T in deep water (Ursell 1947), which gives the long-wave fall-off.
  Waterline: parallel midbody with a square stern and a parabolic bow entrance of length ``bow_fraction``
  Lpp. Port/starboard symmetry X(-b) = X(b), Y(-b) = -Y(b), N(-b) = -N(b) holds by construction.

Body axes x forward, y starboard; beta = relative heading of propagation (0 following, pi head sea).
"""

from __future__ import annotations

import numpy as np
from scipy.special import i1e, k1e

from dpexp.physics.wave_field import WaveField, heading_grid
from dpexp.physics.waves import G, WaveComponents

RHO = 1025.0  #: sea water density, kg/m^3 (as in the MSS vessel files' ``main.rho``)


def _sinc(a: np.ndarray, half: float) -> np.ndarray:
    """I0 = int_{-half}^{half} e^{-i a x} dx / (2 half) = sin(a half) / (a half)."""
    return np.sinc(a * half / np.pi)


def _first_moment(a: np.ndarray, half: float) -> np.ndarray:
    """I1 = int_{-half}^{half} x e^{-i a x} dx = 2 i (a c cos(a c) - sin(a c)) / a^2, c = half."""
    ac = a * half
    small = np.abs(ac) < 1e-4
    a_safe = np.where(small, 1.0, a)
    exact = 2j * (ac * np.cos(ac) - np.sin(ac)) / a_safe**2
    return np.where(small, -2j * a * half**3 / 3.0, exact)


def box_rao(omega: np.ndarray, beta: np.ndarray, Lpp: float, B: float, T: float) -> np.ndarray:
    """Complex surge, sway, yaw RAO of a box (3, *broadcast shape), m/m, m/m, rad/m.

    Froude-Krylov loads of the incident pressure rho g zeta e^{kz} e^{-ik(x cos b + y sin b)} on the
    box's vertical faces (Faltinsen 1990, sec. 3.2), with depth factor (1 - e^{-kT}) / k:
    F_x = rho g c B I0(k sin b) 2i sin(k cos b L/2), F_y = rho g c L I0(k cos b) 2i sin(k sin b B/2),
    N = rho g c 2i [I1(k cos b, L) sin(k sin b B/2) - I1(k sin b, B) sin(k cos b L/2)];
    motion = -load / (w^2 inertia of the displaced water).
    """
    k = np.asarray(omega, dtype=float) ** 2 / G
    beta = np.asarray(beta, dtype=float)
    ax, ay = k * np.cos(beta), k * np.sin(beta)
    ks = np.where(k > 0.0, k, 1.0)
    depth = np.where(k > 0.0, -np.expm1(-ks * T) / ks, T)  # int_{-T}^0 e^{kz} dz
    fx = depth * B * _sinc(ay, B / 2) * 2j * np.sin(ax * Lpp / 2)
    fy = depth * Lpp * _sinc(ax, Lpp / 2) * 2j * np.sin(ay * B / 2)
    nz = depth * 2j * (_first_moment(ax, Lpp / 2) * np.sin(ay * B / 2)
                       - _first_moment(ay, B / 2) * np.sin(ax * Lpp / 2))
    vol = Lpp * B * T
    w2 = np.where(k > 0.0, ks, 1.0)  # w^2 / g, so rho g F / (w^2 rho V) = F / (k V)
    inertia = np.array([vol, vol, vol * (Lpp**2 + B**2) / 12.0])
    out = -np.stack([fx, fy, nz]) / (w2 * inertia.reshape((3,) + (1,) * k.ndim))
    # long-wave limit k -> 0: the hull follows the water, RAO -> -i (cos b, sin b, 0)
    lim = np.stack([-1j * np.cos(beta), -1j * np.sin(beta), 0j * beta])
    return np.where(k > 0.0, out, lim * np.ones_like(out))


def barrier_reflection(k: np.ndarray, T: float) -> np.ndarray:
    """Reflected energy fraction R^2 of a fixed thin surface-piercing barrier of draft T in deep water,
    R^2 = 1 / (1 + (K1(kT) / (pi I1(kT)))^2) (Ursell 1947, Proc. Camb. Phil. Soc. 43:374-382)."""
    x = np.maximum(np.asarray(k, dtype=float) * T, 1e-12)
    ratio = k1e(x) / (np.pi * i1e(x)) * np.exp(-2.0 * x)
    return 1.0 / (1.0 + ratio**2)


def waterline(
    Lpp: float, B: float, bow_fraction: float = 0.3, stern_fraction: float = 0.0, transom: float = 1.0,
    n: int = 80,
) -> tuple[np.ndarray, ...]:
    """Panels of a symmetric ship-like waterline: midpoints (x, y), lengths and outward normals.

    Square stern at x = -Lpp/2, half-breadth B/2 up to x_b = Lpp/2 - bow_fraction Lpp, then a parabolic
    entrance y = B/2 (1 - ((x - x_b) / (Lpp/2 - x_b))^2) to the stem at x = Lpp/2. Optionally a parabolic
    stern run over ``stern_fraction`` Lpp narrowing to a transom of ``transom`` B (default: square stern).
    """
    xb, xs_ = Lpp / 2 - bow_fraction * Lpp, -Lpp / 2 + stern_fraction * Lpp
    xs = np.linspace(-Lpp / 2, Lpp / 2, n + 1)
    half = np.where(xs <= xb, B / 2, B / 2 * (1.0 - ((xs - xb) / (Lpp / 2 - xb)) ** 2))
    if stern_fraction > 0.0:
        run = (1.0 - transom) * ((xs_ - xs) / (stern_fraction * Lpp)) ** 2
        half = np.where(xs < xs_, B / 2 * (1.0 - run), half)
    ys = np.linspace(-half[0], half[0], n // 4 + 1)
    # closed contour: stern (port to starboard), starboard side to the stem, port side back aft
    px = np.concatenate([np.full(ys.size, -Lpp / 2), xs[1:], xs[::-1][1:]])
    py = np.concatenate([ys, half[1:], -half[::-1][1:]])
    dx, dy = np.diff(px), np.diff(py)
    length = np.hypot(dx, dy)
    ok = length > 0.0
    mx, my = (px[:-1] + px[1:]) / 2, (py[:-1] + py[1:]) / 2
    nx, ny = -dy / np.where(ok, length, 1.0), dx / np.where(ok, length, 1.0)
    sgn = np.sign(nx * mx + ny * my + 1e-12)  # make normals point outwards (convex hull)
    return mx[ok], my[ok], length[ok], (nx * sgn)[ok], (ny * sgn)[ok]


def wall_drift_coefficients(
    omega: np.ndarray, beta: np.ndarray, Lpp: float, B: float, T: float, bow_fraction: float = 0.3
) -> np.ndarray:
    """Mean drift per amplitude squared D (3, *shape), N/m^2, N/m^2, N m/m^2 (body axes).

    D = 0.5 rho g R^2(kT) sum_panels (n.d)^2 l (-n) over panels with n.d < 0 (illuminated), moment
    x F_y - y F_x; d = (cos b, sin b) the propagation direction (Faltinsen 1990, sec. 5.3; Ursell 1947).
    """
    omega, beta = np.asarray(omega, float), np.asarray(beta, float)
    mx, my, ln, nx, ny = waterline(Lpp, B, bow_fraction)  # the panel sums depend on beta only
    nd = np.cos(beta)[..., None] * nx + np.sin(beta)[..., None] * ny
    w = np.where(nd < 0.0, nd**2 * ln, 0.0)
    fx, fy = -(w * nx).sum(-1), -(w * ny).sum(-1)
    nz = -(w * (mx * ny - my * nx)).sum(-1)
    scale = 0.5 * RHO * G * barrier_reflection(omega**2 / G, T)
    return scale * np.stack([fx, fy, nz])


def builtin_wave_field(
    components: WaveComponents,
    Lpp: float,
    B: float,
    T: float,
    heading_step_deg: float = 1.0,
    bow_fraction: float = 0.3,
    newman: bool = False,
) -> WaveField:
    """WaveField of the built-in box-RAO and wall-drift model (see the module docstring)."""
    heads = heading_grid(heading_step_deg)
    w = components.omega[:, None]
    rao = box_rao(w, heads[None, :], Lpp, B, T)
    drift = wall_drift_coefficients(w, heads[None, :], Lpp, B, T, bow_fraction)
    drift = drift * components.amplitude[None, :, None] ** 2
    model = f"builtin:box-FK-RAO+wall-drift Lpp={Lpp:g} B={B:g} T={T:g} bow={bow_fraction:g}"
    return WaveField(components, heads, rao.real.copy(), rao.imag.copy(), drift, model, newman)
