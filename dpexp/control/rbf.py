"""Gaussian radial basis functions (Hu et al. 2019, eq. 6; Sec. 4.1 for the centre layout)."""

from __future__ import annotations

import numpy as np


def rbf_centers(low: np.ndarray, high: np.ndarray, nodes: int) -> np.ndarray:
    """Centres kappa_j, shape (nodes, 6): an even linspace per input dimension (Hu et al. 2019, Sec. 4.1)."""
    low, high = np.asarray(low, float), np.asarray(high, float)
    return np.linspace(low, high, nodes)


def rbf(s: np.ndarray, centers: np.ndarray, widths: np.ndarray) -> np.ndarray:
    """beta_j(s) = exp(-||s - kappa_j||^2 / h_j^2), shape (l,) (Hu et al. 2019, eq. 6)."""
    diff = centers - s[None, :]
    return np.exp(-np.sum(diff * diff, axis=1) / widths**2)
