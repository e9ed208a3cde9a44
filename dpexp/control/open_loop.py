"""Open loop (``controller=open_loop``): a constant commanded force and moment, for identification and
model checks. A law component (dpexp.numerics.component) with no state."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numba import njit

from dpexp.numerics.layout import Layout

ROLE = "law"
PARAMS = Layout(("tau", 3))
STATE = Layout()
WORK = Layout()
SIGNALS: dict = {}
P_TAU = PARAMS.offset("tau")


@dataclass(kw_only=True)
class Config:
    name: str = "open_loop"
    component: str = ""
    tau: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])  # N, N, N m


def pack(cfg: Config, ship) -> tuple[np.ndarray, np.ndarray]:
    """The commanded tau (N, N, N m); no state."""
    return PARAMS.pack({"tau": cfg.tau}), STATE.zeros()


@njit(cache=True, inline="always")
def law(p, x, dx, w, eta, nu, c, s, eta_d, tau):
    """tau(t) = the configured tau, whatever the state."""
    for i in range(3):
        tau[i] = p[P_TAU + i]


def twin(p, x, dx, w, eta, nu, c, s, eta_d, tau) -> None:
    """The numpy twin of :func:`law`."""
    tau[:] = PARAMS.get(p, "tau")
