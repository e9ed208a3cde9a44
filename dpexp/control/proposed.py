"""The robust adaptive RBF-NN law of Hu, Du & Krstic (2019), eqs. 10-26, as a pure update.

State: theta (3, l) NN weights and delta_hat (robust-term estimate). ``update`` returns tau and the
state derivatives; the engine integrates them.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from dpexp.control.rbf import rbf
from dpexp.physics.vessel import rotation, rotation_T_dpsi, wrap


@dataclass(frozen=True)
class NNLaw:
    """Parameters of the RBF-NN laws (Hu et al. 2019, Sec. 4.1); diagonal gains as 3-vectors.

    ``robust`` switches on the dead zone (eq. 26) and h_r (eqs. 24-25): False gives the Du et al.
    baseline (eqs. 36-37).
    """

    K1: np.ndarray
    K2: np.ndarray
    centers: np.ndarray  # (l, 6)
    widths: np.ndarray  # (l,)
    Gamma: np.ndarray  # (3,), Gamma_i = Gamma[i] * I_l
    sigma: np.ndarray  # (3,)
    theta0: float = 0.0
    robust: bool = True
    dead_zone: np.ndarray = field(default_factory=lambda: np.zeros(3))
    rho: float = 1.0
    gamma1: float = 0.0
    gamma2: float = 0.0
    delta_hat0: float = 0.0


def backstep(eta: np.ndarray, nu: np.ndarray, eta_d: np.ndarray, K1: np.ndarray):
    """z1, z2 (Hu et al. 2019, eqs. 10-13), the virtual control alpha1 (eq. 15) and its analytic
    derivative alpha1_dot (eq. 14).

    alpha1 = -J^T K1 z1, alpha1_dot = -(dJ^T/dpsi) r K1 z1 - J^T K1 J nu (eta_d constant).
    """
    z1 = eta - eta_d
    z1[2] = wrap(z1[2])
    J = rotation(eta[2])
    alpha1 = -J.T @ (K1 * z1)
    alpha1_dot = -rotation_T_dpsi(eta[2]) @ (K1 * z1) * nu[2] - J.T @ (K1 * (J @ nu))
    return z1, alpha1, nu - alpha1, alpha1_dot


def init(law: NNLaw) -> tuple[np.ndarray, float]:
    """theta(0) = theta0 (all weights), delta_hat(0) (Hu et al. 2019, Sec. 4.1)."""
    return np.full((3, len(law.widths)), law.theta0), law.delta_hat0


def update(law: NNLaw, eta: np.ndarray, nu: np.ndarray, eta_d: np.ndarray, theta: np.ndarray,
           delta_hat: float):
    """tau and the adaptive-state derivatives.

    tau = -J^T z1 - K2 z2 + [theta_i^T beta] + h_r (eq. 23), h_r = -z2 d^2/(d ||z2|| + rho) (eq. 24),
    delta_hat_dot = gamma1 (||z2|| - gamma2 delta_hat) (eq. 25), theta_i_dot = -Gamma_i (beta z2_i +
    sigma_i theta_i) where |z2_i| >= b_i, else 0 (eq. 26). With ``law.robust`` False: eqs. 36-37.

    Returns
    -------
    tau : ndarray (3,)
    theta_dot : ndarray (3, l)
    delta_hat_dot : float
    alpha1_dot : ndarray (3,)
    """
    z1, _, z2, alpha1_dot = backstep(eta, nu, eta_d, law.K1)
    beta = rbf(np.concatenate([nu, alpha1_dot]), law.centers, law.widths)
    tau = -rotation(eta[2]).T @ z1 - law.K2 * z2 + theta @ beta
    theta_dot = -law.Gamma[:, None] * (np.outer(z2, beta) + law.sigma[:, None] * theta)
    if not law.robust:
        return tau, theta_dot, 0.0, alpha1_dot
    nz2 = float(np.linalg.norm(z2))
    tau = tau - z2 * delta_hat**2 / (delta_hat * nz2 + law.rho)
    theta_dot[np.abs(z2) < law.dead_zone] = 0.0
    return tau, theta_dot, law.gamma1 * (nz2 - law.gamma2 * delta_hat), alpha1_dot
