"""The ideal actuator stage (``actuators=ideal``, the default and the paper's set-up): the commanded
force is applied exactly and without limit, u = tau. A component of role ``actuator``
(dpexp.numerics.component); the loop with it is dpexp.core.loop itself, which applies tau directly."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from dpexp.numerics.layout import Layout

ROLE = "actuator"
PARAMS = Layout()
STATE = Layout()
WORK = Layout()
SIGNALS: dict = {}


@dataclass(kw_only=True)
class Config:
    name: str = "ideal"
    component: str = ""


def pack(cfg: Config, ship) -> tuple[np.ndarray, np.ndarray]:
    """No parameters, no state."""
    return PARAMS.zeros(), STATE.zeros()


@njit(cache=True, inline="always")
def actuator(p, x, dx, w, tau, nu, c, s, u):
    """u = tau."""
    for i in range(3):
        u[i] = tau[i]
