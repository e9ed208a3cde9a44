"""The proposed law of Hu, Du & Krstic (2019), eqs. 10-26 (``controller=proposed``): the component
entry of the shared RBF-NN kernel :mod:`dpexp.control.nn` with the dead zone and the robust term on."""

from __future__ import annotations

from dataclasses import dataclass

from dpexp.control.nn import PARAMS, SIGNALS, STATE, WORK, NNLawConfig, law, nn_metrics, pack_nn, scaled, twin

__all__ = ["PARAMS", "SIGNALS", "STATE", "WORK", "Config", "law", "metrics", "pack", "resolve", "twin"]
ROLE = "law"


@dataclass(kw_only=True)
class Config(NNLawConfig):
    """The proposed law: the NN fields plus the dead zone (eq. 26) and the robust term (eqs. 24-25)."""

    dead_zone_scale: float = 1.0  # multiplies dead_zone
    dead_zone: list[float]
    rho: float
    gamma1: float
    gamma2: float
    delta_hat0: float


def pack(cfg: Config, ship):
    """Parameters and initial state (theta(0) = theta0, delta_hat(0) = delta_hat0; Sec. 4.1)."""
    return pack_nn(cfg, robust=True)


def resolve(cfg: Config) -> Config:
    """The gains times their scale factors (K1, K2, Gamma, dead_zone), the factors then 1."""
    return scaled(cfg, ("dead_zone",))


def metrics(x, tails: dict) -> dict[str, float]:
    """Norms of the final NN weights and the final delta_hat."""
    return nn_metrics(x, tails, robust=True)
