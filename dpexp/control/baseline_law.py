"""The Du et al. baseline (Hu et al. 2019, eqs. 36-37; ``controller=baseline``): the shared RBF-NN
kernel :mod:`dpexp.control.nn` without the dead zone and without the robust term h_r."""

from __future__ import annotations

from dataclasses import dataclass

from dpexp.control.nn import PARAMS, SIGNALS, STATE, WORK, NNLawConfig, law, nn_metrics, pack_nn, scaled, twin

__all__ = ["PARAMS", "SIGNALS", "STATE", "WORK", "Config", "absent", "law", "metrics", "pack", "resolve",
           "twin"]
ROLE = "law"


@dataclass(kw_only=True)
class Config(NNLawConfig):
    """The baseline: the NN fields only (eq. 37: theta_dot = -Gamma (beta z2 + sigma theta))."""

    name: str = "baseline"


def pack(cfg: Config, ship):
    """Parameters and initial state (theta(0) = theta0; delta_hat stays 0)."""
    return pack_nn(cfg, robust=False)


def resolve(cfg: Config) -> Config:
    """The gains times their scale factors (K1, K2, Gamma), the factors then 1."""
    return scaled(cfg)


def absent(cfg: Config) -> set[str]:
    """The baseline has no robust term: delta_hat is not logged."""
    return {"delta_hat"}


def metrics(x, tails: dict) -> dict[str, float]:
    """Norms of the final NN weights."""
    return nn_metrics(x, tails, robust=False)
