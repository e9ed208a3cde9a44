"""The documented range of every number of the config schemas (:mod:`dpexp.config.schema`): bounds,
units and the reasons for them; :class:`ConfigError` and the checks of one number against its range
(used by :mod:`dpexp.config.validation` and :mod:`dpexp.config.checks`)."""

from __future__ import annotations

import re
from typing import Any, NamedTuple


class Range(NamedTuple):
    """The allowed values of a numeric field (of every entry of a list field): ``low <= value <= high``
    (``low < value`` when ``open_low``), in ``unit``; ``why`` is where the bounds come from. Bounds are
    generous physical limits: every value inside must give a run, not a traceback."""

    low: float
    high: float
    unit: str = ""
    why: str = ""
    open_low: bool = False


MAX_SEED = 2**63 - 1  # run.h5 stores sim.seed as an HDF5 int64 attribute
ANGLE = Range(-360.0, 720.0, "deg", "one turn beyond either end of 0..360")
RANGES: dict[str, Range] = {
    # ship: model-basin hulls (~1 m, kg) to the largest ships afloat (458 m, 6.6e8 kg)
    "ship.Lpp": Range(0.1, 1000.0, "m", "model basins to the largest hulls"),
    "ship.B": Range(0.01, 500.0, "m"),
    "ship.T": Range(0.01, 100.0, "m", "draught (semisub 21 m)"),
    "ship.mass": Range(1.0, 1e10, "kg"),
    "ship.M": Range(-1e15, 1e15, "kg, kg m, kg m^2", "entries; also symmetric positive definite"),
    "ship.D": Range(-1e15, 1e15, "N s/m, N s, N m s", "entries; the diagonal also >= 0"),
    "ship.crossflow_cd": Range(0.0, 5.0, "", "Hoerner's 2-D coefficients lie in 0.5..2", open_low=True),
    "ship.wind.AF": Range(0.0, 1e5, "m^2", "frontal; a 400 m container ship has ~4e3 m^2", open_low=True),
    "ship.wind.AL": Range(0.0, 1e5, "m^2", "lateral; a 400 m container ship has ~2.4e4 m^2", open_low=True),
    "ship.wind.sL": Range(-1000.0, 1000.0, "m"),
    "ship.wind.Loa": Range(0.1, 1000.0, "m"),
    # thruster layouts (entries of ship.thrusters; every entry's fields)
    "ship.thrusters.x": Range(-1000.0, 1000.0, "m", "within the longest hulls"),
    "ship.thrusters.y": Range(-500.0, 500.0, "m"),
    "ship.thrusters.thrust_max": Range(0.0, 1e5, "kN", "100 MN: beyond any thruster", open_low=True),
    "ship.thrusters.n_max": Range(0.0, 1e5, "rpm", open_low=True),
    "ship.thrusters.K": Range(0.0, 1e6, "N/rpm^2", "Fossen's supply vessel: 3.2 and 31.2", open_low=True),
    "ship.thrusters.T_n": Range(0.01, 1000.0, "s", "and >= sim.dt / 2 (RK4 stability)"),
    "ship.thrusters.angle_min": Range(-360.0, 360.0, "deg"),
    "ship.thrusters.angle_max": Range(-360.0, 360.0, "deg"),
    "ship.thrusters.rate": Range(0.0, 360.0, "deg/s", "azimuths turn at 2..30 deg/s", open_low=True),
    "ship.thrusters.angle0": Range(-360.0, 360.0, "deg", "and within angle_min..angle_max"),
    # sea: waves (JONSWAP and the MSS-style draw), current, wind, slowly varying bias
    "sea.waves.hs": Range(0.0, 30.0, "m", "the highest measured seas have Hs ~ 20 m"),
    "sea.waves.omega_p": Range(0.05, 10.0, "rad/s", "peak periods 0.6 s (model basin) to 125 s"),
    "sea.waves.direction": ANGLE,
    "sea.waves.gamma": Range(1.0, 20.0, "", "JONSWAP peak enhancement (DNV: 1..5)"),
    "sea.waves.n_freq": Range(1, 500, "", "frequencies; n_freq x n_dir components size the wave tables"),
    "sea.waves.n_dir": Range(1, 180, "", "direction cells over 180 deg"),
    "sea.waves.spreading_s": Range(1, 50, "", "cos^2s spreading; its factorials overflow beyond s ~ 80"),
    "sea.waves.heading_step": Range(0.1, 90.0, "deg", "3600 to 4 headings in the tables"),
    "sea.current.speed": Range(0.0, 10.0, "m/s", "the fastest tidal races reach ~5 m/s"),
    "sea.current.direction": ANGLE,
    "sea.wind.speed": Range(0.0, 100.0, "m/s", "beyond hurricane force"),
    "sea.wind.direction": ANGLE,
    "sea.bias.b0": Range(-1e7, 1e7, "kN, kN, kN m", "10 GN: beyond any environmental load"),
    "sea.bias.T": Range(1.0, 1e7, "s", "Markov time constants: a slow bias"),
    "sea.bias.std": Range(0.0, 1e7, "kN, kN, kN m"),
    # sensors (Hu et al. 2019, eqs. 34-35)
    "sensors.noise_std": Range(0.0, 100.0, "m, m, deg"),
    "sensors.lowpass_T": Range(0.0, 1000.0, "s", "0 switches the low-pass off"),
    "sensors.notch_num": Range(0.0, 1e4, "", "s^2, s, 1 coefficients", open_low=True),
    "sensors.notch_den": Range(0.0, 1e4, "", "positive: a stable filter", open_low=True),
    # controller: the NN laws (proposed, baseline) and open_loop
    "controller.K1": Range(0.0, 100.0, "1/s", "paper 1.2e-2..2e-2", open_low=True),
    "controller.K2": Range(0.0, 1e15, "N s/m, N s/m, N m s", "paper 2e6, 2e9", open_low=True),
    "controller.nodes": Range(1, 1000, "", "RBF nodes per DOF; they size the state and the log"),
    "controller.center_low": Range(-1e4, 1e4, "m/s, m/s, rad/s, m/s^2, m/s^2, rad/s^2"),
    "controller.center_high": Range(-1e4, 1e4, "m/s, m/s, rad/s, m/s^2, m/s^2, rad/s^2"),
    "controller.width": Range(1e-6, 1e4, "", "RBF width h (paper 5)"),
    "controller.Gamma": Range(0.0, 1e15, "", "paper 1e2, 1e4", open_low=True),
    "controller.sigma": Range(0.0, 1.0, "", "sigma-modification (paper 1e-8..1e-5)", open_low=True),
    "controller.theta0": Range(-1e10, 1e10, "N", "initial NN weights"),
    "controller.K1_scale": Range(0.0, 1000.0, "", open_low=True),
    "controller.K2_scale": Range(0.0, 1000.0, "", open_low=True),
    "controller.Gamma_scale": Range(0.0, 1000.0, "", open_low=True),
    "controller.dead_zone_scale": Range(0.0, 1000.0, ""),
    "controller.dead_zone": Range(0.0, 1000.0, "m/s, m/s, rad/s", "|z2| below which weights freeze"),
    "controller.rho": Range(0.0, 1e15, "", "paper 1e3", open_low=True),
    "controller.gamma1": Range(0.0, 1e15, "", "paper 3e4", open_low=True),
    "controller.gamma2": Range(0.0, 1000.0, "", "paper 5e-8"),
    "controller.delta_hat0": Range(0.0, 1e15, "N", "paper 10", open_low=True),
    "controller.tau": Range(-1e12, 1e12, "N, N, N m", "beyond any thruster"),
    # controller: the PID law (dpexp.control.pid_law, its RANGES)
    "controller.omega_n": Range(0.0, 10.0, "rad/s", "DP loops 0.03..0.3; also Kd >= 0", open_low=True),
    "controller.zeta": Range(0.0, 10.0, "", "relative damping (usual 1)", open_low=True),
    "controller.ki_ratio": Range(0.0, 10.0, "", "Ki = ki_ratio omega_n Kp (usual 0.1)"),
    "controller.Kp": Range(0.0, 1e15, "N/m, N/m, N m/rad", "tuning: direct"),
    "controller.Kd": Range(0.0, 1e15, "N s/m, N s/m, N m s/rad", "tuning: direct"),
    "controller.Ki": Range(0.0, 1e15, "N/(m s), N/(m s), N m/(rad s)", "tuning: direct"),
    "controller.tau_max": Range(0.0, 1e12, "N, N, N m", "beyond any thruster", open_low=True),
    "controller.T_aw": Range(0.0, 1e7, "s", "back-calculation time constant", open_low=True),
    # sim: durations up to ~116 days; positions and velocities also within max_position/max_velocity
    "sim.duration": Range(0.0, 1e7, "s", "a whole multiple of sim.dt", open_low=True),
    "sim.dt": Range(1e-4, 10.0, "s", "fixed RK4 step (MSS: 0.05)"),
    "sim.log_dt": Range(1e-4, 1e7, "s", "a whole multiple of sim.dt"),
    "sim.seed": Range(0, MAX_SEED, "", "an HDF5 int64 attribute in run.h5"),
    "sim.eta0": Range(-1e7, 1e7, "m", "and |x|, |y| <= sim.max_position"),
    "sim.eta0[2]": ANGLE,
    "sim.nu0": Range(-1000.0, 1000.0, "m/s", "and |u|, |v| <= sim.max_velocity"),
    "sim.nu0[2]": Range(-1e5, 1e5, "deg/s", "and |r| <= sim.max_velocity in rad/s"),
    "sim.eta_d": Range(-1e7, 1e7, "m", "and |x_d|, |y_d| <= sim.max_position"),
    "sim.eta_d[2]": ANGLE,
    "sim.settle_band": Range(0.0, 1e4, "m, m, deg", open_low=True),
    "sim.max_position": Range(0.0, 1e7, "m", "|x| or |y| beyond it is a divergence", open_low=True),
    "sim.max_velocity": Range(0.0, 1000.0, "m/s, rad/s", "beyond it is a divergence", open_low=True),
    # capability (dpexp/conf/capability/default.yaml); its directions: checks.check_capability
    "capability.seeds": Range(1, 1000, "", "time-domain runs per direction and level"),
    "capability.duration": Range(0.0, 1e6, "s", "and > capability.transient", open_low=True),
    "capability.transient": Range(0.0, 1e6, "s", "and < capability.duration"),
    "capability.max_excursion": Range(0.0, 1e4, "m", open_low=True),
    "capability.max_heading": Range(0.0, 180.0, "deg", open_low=True),
    "capability.dynamic_factor": Range(1.0, 10.0, "", "DNV-ST-0111 Level 1: 1.25"),
    "capability.tol": Range(1e-3, 11.0, "levels", "the dynamic bisection's width (at most 14 rounds)"),
    # tune (dpexp/conf/tune/); its space and objectives: dpexp.apps.tune_space, dpexp.apps.tune_objective
    "tune.n_trials": Range(1, 100_000, "", "the study's total number of trials"),
    "tune.batch": Range(1, 4096, "", "trials asked and run at once"),
    "tune.seed": Range(0, MAX_SEED, "", "the sampler's seed"),
    "tune.seeds": Range(1, 1000, "", "runs per trial, their metrics averaged"),
    "tune.stale_after": Range(1.0, 1e7, "s", "a running trial of another machine older than this is lost"),
}
LENGTHS: dict[str, int] = {"controller.center_low": 6, "controller.center_high": 6}  # other lists: 3


class ConfigError(ValueError):
    """A bad configuration value; ``str(err)`` is a single line naming the field."""

    def __init__(self, message: object) -> None:
        super().__init__(" ".join(str(message).splitlines()))


def show(value: Any) -> str:
    """A value as written in a message: its repr, shortened to 60 characters."""
    try:
        text = repr(value)
    except ValueError:  # an int beyond Python's digit limit for str()
        text = f"<an integer of {value.bit_length()} bits>" if isinstance(value, int) else "<a value>"
    return text if len(text) <= 60 else text[:57] + "..."


def _fmt(x: float) -> str:
    return str(x) if isinstance(x, int) else f"{x:g}"


def range_of(path: str) -> Range | None:
    """The documented range of a dotted field (``sim.eta0[2]``, ``ship.M[0][1]``), or None."""
    return RANGES.get(path) or RANGES.get(re.sub(r"(\[\d+\])+$", "", path)) \
        or RANGES.get(re.sub(r"\[\d+\]", "", path))  # an entry of a list of mappings (ship.thrusters)


def range_text(path: str, rng: Range) -> str:
    """``0 <= hs <= 30 m`` for ``sea.waves.hs``."""
    name = path.rsplit(".", 1)[-1]
    text = f"{_fmt(rng.low)} {'<' if rng.open_low else '<='} {name} <= {_fmt(rng.high)}"
    return f"{text} {rng.unit}".rstrip()


def _allowed(path: str) -> str:
    rng = range_of(path)
    return f"; allowed: {range_text(path, rng)}" if rng else ""


def in_range(value: float, path: str) -> None:
    """ConfigError unless ``value`` is inside the documented range of ``path`` (NaN never is)."""
    rng = range_of(path)
    if rng is None:
        return
    above = rng.low < value if rng.open_low else rng.low <= value
    if not (above and value <= rng.high):
        raise ConfigError(f"{path}: {show(value)} is not allowed; allowed: {range_text(path, rng)}")


def number(value: Any, path: str, kind: type) -> float | int:
    """``value`` as an int or a float (bools and strings refused), or ConfigError naming ``path``."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        what = "an integer" if kind is int else "a number"
        raise ConfigError(f"{path}: expected {what}, got {show(value)}{_allowed(path)}")
    if kind is int:
        if isinstance(value, float) and not value.is_integer():
            raise ConfigError(f"{path}: expected an integer, got {show(value)}{_allowed(path)}")
        return int(value)
    try:
        return float(value)
    except OverflowError:  # an int beyond the float range
        raise ConfigError(f"{path}: {show(value)} is not allowed{_allowed(path)}") from None
