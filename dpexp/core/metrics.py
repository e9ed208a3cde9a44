"""Run metrics: settling time, mean absolute deviations, IAE, control energy and weight norms.

The settling time is the paper's (Hu et al. 2019, Table 1): the first time after which x, y and psi all
stay within sim.settle_band (3 m, 3 m, 1 deg) for the rest of the run; NaN if the run ends outside.
The paper does not define "mean deviation": dpexp gives mean |e| over the whole run and after settling.
All integrals are rectangle sums over every RK4 step t_k (not the decimated log), of the true
low-frequency position error e = eta - eta_d (heading error wrapped). Units: SI (m, rad, N, N m, s),
written as pint and cf-xarray parse them ("N^2 m^2 s"; "1": dimensionless; "": none, theta_norm).
"""

from __future__ import annotations

import numpy as np

from dpexp.numerics.layout import ACC

AXES = ("north", "east", "yaw")
DOFS = ("surge", "sway", "yaw")

UNITS = {
    "settling_time": "s",
    **{f"mean_abs_{a}": u for a, u in zip(AXES, ("m", "m", "rad"), strict=True)},
    **{f"mean_abs_{a}_settled": u for a, u in zip(AXES, ("m", "m", "rad"), strict=True)},
    **{f"iae_{a}": u for a, u in zip(AXES, ("m s", "m s", "rad s"), strict=True)},
    **{f"control_energy_{d}": u for d, u in zip(DOFS, ("N^2 s", "N^2 s", "N^2 m^2 s"), strict=True)},
    **{f"theta_norm_{d}": u for d, u in zip(DOFS, ("N", "N", "N m"), strict=True)},
    "theta_norm": "",  # the Frobenius norm of all three rows (N, N, N m): no one unit
    "delta_hat_final": "N",
    **{f"integral_final_{a}": u for a, u in zip(AXES, ("m s", "m s", "rad s"), strict=True)},  # the PID's
    # the thruster stage (dpexp.physics.thrusters)
    "saturation_fraction": "1",
    **{f"allocation_error_{d}": u for d, u in zip(DOFS, ("N s", "N s", "N m s"), strict=True)},
    "thruster_energy": "J", "mean_power": "W", "peak_power": "W",
    "duration": "s",
}


def compute_metrics(acc: np.ndarray, steps: int, dt: float, status: str) -> dict[str, float]:
    """Metrics of one run from the engine's accumulators (a law's own metrics, such as the NN weight
    norms, come from its component's ``metrics``).

    Parameters
    ----------
    acc : ndarray
        The engine's accumulators (layout dpexp.numerics.layout.ACC).
    steps, dt :
        Steps integrated and the step (s); the simulated horizon is steps * dt.
    status : str
        ``ok`` or ``diverged``; a diverged run has no settling time.
    """
    horizon = steps * dt
    sums = ACC.unpack(acc)
    t_out = float(sums["t_out"][0])
    settled = status == "ok" and t_out < horizon - 0.5 * dt
    out: dict[str, float] = {"duration": horizon, "settling_time": t_out if settled else float("nan")}
    for i, a in enumerate(AXES):
        total = float(sums["abs_error"][i])
        out[f"mean_abs_{a}"] = total / horizon if horizon > 0 else float("nan")
        after = (total - float(sums["abs_error_out"][i])) / (horizon - t_out) if settled else float("nan")
        out[f"mean_abs_{a}_settled"] = after
        out[f"iae_{a}"] = total
        out[f"control_energy_{DOFS[i]}"] = float(sums["energy"][i])
    return out
