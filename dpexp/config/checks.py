"""Value checks of a typed config, called by :func:`dpexp.config.validation.validate`: choices, every
number of the schema inside its documented range (:data:`dpexp.config.ranges.RANGES`), then the relations
between fields. Each failure is a one-line :class:`~dpexp.config.validation.ConfigError` naming the field and
what is allowed.
"""

from __future__ import annotations

import dataclasses
import json
import math
from typing import Any

import numpy as np

from dpexp.config.components import (
    CONTROLLERS,
    SENSOR_CHAIN,
    actuator_of,
    law_of,
    load_of,
    observer_of,
    packed,
    packed_actuator,
    packed_loads,
    packed_observer,
    packed_sensor,
    sensor_of,
)
from dpexp.config.ranges import LENGTHS, RANGES, ConfigError, in_range, number, show
from dpexp.config.schema import (
    CHOICES,
    MAX_GRID_POINTS,
    CapabilityConfig,
    Config,
    GridConfig,
    SimConfig,
    TuneConfig,
)
from dpexp.config.ship_checks import check_ship
from dpexp.numerics.component import FEEDS, ComponentError, feeds

MATRICES = ("ship.M", "ship.D")
GRID_MODES = ("product", "zip")
CAPABILITY_DRIFT = ("newman", "mean")  # capability.drift: sea.waves.newman true | false in its runs
MAX_BATCH = 4096  # sim.batch: points of one lockstep batch (each holds its whole run's log)
AUTO_BATCH = 16  # sim.batch=auto: points per batch ...
AUTO_BATCH_BYTES = 32 * 2**20  # ... while their logs stay under this (dpexp.core.batch holds them all)
TUNE_SAMPLERS = ("auto", "tpe", "nsga2", "random")  # tune.sampler (dpexp.apps.tune_study)


def check_values(cfg: Config) -> None:
    """Choices, ranges and relations of a typed config; ConfigError (one line) on the first bad one."""
    for key, allowed in CHOICES.items():
        group, *rest = key.split(".")
        value = getattr(cfg, group)
        for part in rest:
            value = getattr(value, part)
        if value not in allowed:
            raise ConfigError(f"{key}: {show(value)} is not allowed; allowed: {', '.join(allowed)}")
    for f in dataclasses.fields(cfg):
        if f.name not in ("grid", "capability", "tune", "objective", "controller", "loads", "actuators",
                          "sensors"):
            check_ranges(getattr(cfg, f.name), f.name)
    check_ship(cfg.ship)
    _check_sim(cfg.sim)
    _check_law(cfg)
    w = cfg.sea.waves
    if w.enabled and w.hs <= 0:
        raise ConfigError(f"sea.waves.hs: {show(w.hs)} is not allowed with sea.waves.enabled: true; allowed: "
                          "hs > 0, or enabled: false")
    if not cfg.paths.runs.strip():
        raise ConfigError("paths.runs: empty path; allowed: a directory, e.g. runs")
    if cfg.grid is not None:
        check_grid(cfg.grid, cfg)
    if cfg.capability is not None:
        check_capability(cfg.capability)
    if cfg.tune is not None:
        check_tune(cfg.tune)


def check_ranges(node: Any, path: str) -> None:
    """Every number of a dataclass tree (every entry of its lists and matrices) inside its documented
    range, and every list of its length (:data:`dpexp.config.ranges.LENGTHS`, else 3)."""
    for f in dataclasses.fields(node):
        value, key = getattr(node, f.name), f"{path}.{f.name}"
        if dataclasses.is_dataclass(value):
            check_ranges(value, key)
        elif isinstance(value, list) and value and all(dataclasses.is_dataclass(v) for v in value):
            for i, entry in enumerate(value):  # a list of mappings: every entry (ship.thrusters)
                check_ranges(entry, f"{key}[{i}]")
        elif key in MATRICES:
            matrix(value, key)
        elif isinstance(value, list) and key in RANGES:
            n = LENGTHS.get(key, 3)
            if len(value) != n:
                raise ConfigError(f"{key}: expected {n} values, got {len(value)} ({show(value)})")
            for i, v in enumerate(value):
                in_range(v, f"{key}[{i}]")
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            in_range(value, key)


def _check_law(cfg: Config) -> None:
    """The law's numbers (a built-in law's against RANGES; a law of a user's own finite and inside its
    module's RANGES), then its packed vectors against its layouts (dpexp.config.components.packed)."""
    comp = law_of(cfg.controller)
    if comp.spec in CONTROLLERS.values():
        check_ranges(cfg.controller, "controller")
    else:
        _user_numbers(cfg.controller, "controller", getattr(comp.module, "RANGES", {}))
    for name, entry in cfg.loads.items():
        _user_numbers(entry, f"loads.{name}", getattr(load_of(name, entry).module, "RANGES", {}))
    _user_numbers(cfg.actuators, "actuators", getattr(actuator_of(cfg.actuators).module, "RANGES", {}))
    sensor = sensor_of(cfg.sensors)
    if sensor.spec == SENSOR_CHAIN:
        check_ranges(cfg.sensors, "sensors")
    else:
        _user_numbers(cfg.sensors, "sensors", getattr(sensor.module, "RANGES", {}))
    observer = observer_of(cfg.observer)
    if observer is not None:
        _user_numbers(cfg.observer, "observer", getattr(observer.module, "RANGES", {}))
    _check_feeds(cfg, observer is not None)
    try:  # every pack is tried: sizes, and relations such as a PID's Kd >= 0
        packed(cfg)
        packed_loads(cfg)
        packed_actuator(cfg)
        packed_observer(cfg)
        packed_sensor(cfg)
    except ComponentError as err:
        raise ConfigError(str(err)) from None


def _check_feeds(cfg: Config, observed: bool) -> None:
    """The law's ``position`` and ``velocity`` among FEEDS, and an observer when one asks for it."""
    for key, value in zip(FEEDS, feeds(cfg.controller), strict=True):
        if value not in FEEDS[key]:
            allowed = ", ".join(FEEDS[key])
            raise ConfigError(f"controller.{key}: {show(value)} is not allowed; allowed: {allowed}")
        if value == "observer" and not observed:
            raise ConfigError(f"controller.{key}: 'observer' needs an observer (observer=none); allowed: "
                              f"observer=passive, or controller.{key}={FEEDS[key][0]}")


def _user_numbers(entry: Any, path: str, ranges: dict) -> None:
    """Every number of a user component's config entry finite and inside its module's RANGES."""
    for f in dataclasses.fields(entry):
        value = getattr(entry, f.name)
        for i, v in enumerate(value if isinstance(value, list) else [value]):
            key = f"{path}.{f.name}" + (f"[{i}]" if isinstance(value, list) else "")
            if isinstance(v, (int, float)) and not isinstance(v, bool):
                _user_range(v, key, ranges.get(f.name))


def _user_range(value: float, key: str, rng: tuple | None) -> None:
    """A number of a user's law: finite, and inside ``rng`` = (low, high[, unit]) if its module gives one."""
    if not math.isfinite(value):
        raise ConfigError(f"{key}: {show(value)} is not allowed; allowed: a finite number")
    if rng is not None and not rng[0] <= value <= rng[1]:
        unit = f" {rng[2]}" if len(rng) > 2 else ""
        raise ConfigError(f"{key}: {show(value)} is not allowed; allowed: {rng[0]:g} <= "
                          f"{key.rsplit('.', 1)[-1].split('[')[0]} <= {rng[1]:g}{unit}")


def matrix(value: Any, path: str) -> np.ndarray:
    """A 3x3 matrix of numbers, each inside the range of ``path``, as an array."""
    rows = value if isinstance(value, (list, tuple)) else ()
    if len(rows) != 3 or not all(isinstance(r, (list, tuple)) and len(r) == 3 for r in rows):
        raise ConfigError(f"{path}: expected a 3x3 matrix of numbers, e.g. [[1,0,0],[0,1,0],[0,0,1]], "
                          f"got {show(value)}")
    for i, row in enumerate(rows):
        for j, v in enumerate(row):
            in_range(number(v, f"{path}[{i}][{j}]", float), f"{path}[{i}][{j}]")
    return np.array(rows, dtype=float)


def whole_multiple(value: float, dt: float, path: str) -> None:
    """ConfigError unless ``value`` (s) is a whole multiple (>= 1) of the step ``dt``."""
    r = value / dt
    if value < dt or abs(r - round(r)) > max(1e-9, 1e-12 * r):
        raise ConfigError(f"{path}: {show(value)} is not allowed; allowed: a whole multiple of sim.dt = "
                          f"{dt:g} s")


def batch_size(value: Any, log_bytes: float = 0.0) -> int:
    """The points per lockstep batch of ``sim.batch`` for runs of ``log_bytes`` of log each (0:
    ``off``): ``auto`` is AUTO_BATCH points, fewer where their logs would pass AUTO_BATCH_BYTES (one
    point, i.e. off, for runs of that much log or more); ConfigError (one line) unless it is ``auto``,
    ``off`` or a whole number from 1 to MAX_BATCH."""
    if value == "off":
        return 0
    if value == "auto":
        return min(AUTO_BATCH, max(1, int(AUTO_BATCH_BYTES // max(log_bytes, 1.0))))
    ok = isinstance(value, int) and not isinstance(value, bool) and 1 <= value <= MAX_BATCH
    if not ok:
        raise ConfigError(f"sim.batch: {show(value)} is not allowed; allowed: auto, off, or a whole number "
                          f"of points from 1 to {MAX_BATCH}")
    return value


def _check_sim(sim: SimConfig) -> None:
    """Durations whole multiples of dt; the initial state and the set-point inside the divergence limits
    (a run would otherwise end ``diverged`` at its first step); the batch size."""
    batch_size(sim.batch)
    whole_multiple(sim.duration, sim.dt, "sim.duration")
    whole_multiple(sim.log_dt, sim.dt, "sim.log_dt")
    for name in ("eta0", "eta_d"):
        for i in (0, 1):
            v = getattr(sim, name)[i]
            if abs(v) > sim.max_position:
                raise ConfigError(f"sim.{name}[{i}]: {show(v)} is not allowed; allowed: |{name}[{i}]| <= "
                                  f"sim.max_position = {sim.max_position:g} m")
    for i, (v, unit, scale) in enumerate(zip(sim.nu0, ("m/s", "m/s", "deg/s"), (1.0, 1.0, math.pi / 180),
                                             strict=True)):
        if abs(v) * scale > sim.max_velocity:
            limit = sim.max_velocity / scale
            raise ConfigError(f"sim.nu0[{i}]: {show(v)} is not allowed; allowed: |nu0[{i}]| <= "
                              f"sim.max_velocity = {limit:g} {unit}")


def check_grid(grid: GridConfig, cfg: Config) -> None:
    """A grid's mode, its keys (fields of the config outside ``grid``), non-empty lists, and its size."""
    if grid.mode not in GRID_MODES:
        raise ConfigError(f"grid.mode: {show(grid.mode)} is not allowed; allowed: {', '.join(GRID_MODES)}")
    if not grid.params:
        raise ConfigError("grid.params: no parameters; allowed: a mapping of config keys to lists of values")
    for key, values in grid.params.items():
        if not _has_field(cfg, key):
            raise ConfigError(f"grid.params.{key}: unknown key; allowed: a config field such as "
                              "controller.K2_scale")
        if not values:
            raise ConfigError(f"grid.params.{key}: empty list; allowed: a list of one or more values")
        for i, v in enumerate(values):
            try:  # a point's overrides are written as text (dpexp.apps.sweep.grid_points)
                json.dumps(v) if isinstance(v, (list, dict)) else str(v)
            except (TypeError, ValueError):
                raise ConfigError(f"grid.params.{key}[{i}]: {show(v)} is not allowed; allowed: values of "
                                  f"{key}") from None
    sizes = [len(v) for v in grid.params.values()]
    if grid.mode == "zip" and len(set(sizes)) > 1:
        raise ConfigError(f"grid.params: with mode zip every list must have the same length (got {sizes})")
    total = sizes[0] if grid.mode == "zip" else math.prod(sizes)
    if total > MAX_GRID_POINTS:
        raise ConfigError(f"grid.params: {total} points is not allowed; allowed: at most {MAX_GRID_POINTS} "
                          "points in one grid")


def _has_field(cfg: Config, key: str) -> bool:
    """Whether the dotted ``key`` names a field of the typed config outside ``grid``."""
    node: Any = cfg
    parts = key.split(".")
    if parts[0] == "grid":
        return False
    for part in parts:
        if not (dataclasses.is_dataclass(node) and part in {f.name for f in dataclasses.fields(node)}):
            return False
        node = getattr(node, part)
    return True


def check_capability(cap: CapabilityConfig) -> None:
    """A capability study's numbers, its directions (0 <= d < 360 deg, distinct), its scale, its transient
    inside its duration and no gusts (dpexp has no gust model)."""
    from dpexp.physics.capability.scale import SCALES

    check_ranges(cap, "capability")
    if not cap.directions:
        raise ConfigError("capability.directions: empty list; allowed: directions in 0 <= d < 360 deg")
    for i, d in enumerate(cap.directions):
        if not 0.0 <= d < 360.0:
            raise ConfigError(f"capability.directions[{i}]: {show(d)} is not allowed; allowed: "
                              "0 <= direction < 360 deg (where the environment comes from, 0 head-on)")
    if len(set(cap.directions)) != len(cap.directions):
        raise ConfigError(f"capability.directions: {show(cap.directions)} repeats a direction; allowed: "
                          "distinct directions")
    if cap.levels not in SCALES:
        raise ConfigError(f"capability.levels: {show(cap.levels)} is not allowed; allowed: "
                          f"{', '.join(SCALES)}")
    if cap.transient is not None and cap.transient >= cap.duration:
        raise ConfigError(f"capability.transient: {show(cap.transient)} is not allowed; allowed: 0 <= "
                          f"transient < capability.duration = {cap.duration:g} s")
    if cap.gusts:
        raise ConfigError("capability.gusts: True is not allowed; allowed: False (dpexp has no wind-gust "
                          "model yet)")
    if not cap.out.strip():
        raise ConfigError("capability.out: empty path; allowed: a directory, e.g. runs/capability")
    if cap.drift not in CAPABILITY_DRIFT:
        raise ConfigError(f"capability.drift: {show(cap.drift)} is not allowed; allowed: "
                          f"{', '.join(CAPABILITY_DRIFT)}")


def check_tune(tune: TuneConfig) -> None:
    """A study's numbers, its sampler, its name and its out directory (its search space, objectives and
    constraints need the composed config: dpexp.apps.tune_space, dpexp.apps.tune_objective)."""
    check_ranges(tune, "tune")
    if tune.sampler not in TUNE_SAMPLERS:
        raise ConfigError(f"tune.sampler: {show(tune.sampler)} is not allowed; allowed: "
                          f"{', '.join(TUNE_SAMPLERS)}")
    if not tune.study.strip():
        raise ConfigError("tune.study: empty name; allowed: a name such as example1_settling")
    if not tune.out.strip():
        raise ConfigError("tune.out: empty path; allowed: a directory, e.g. runs/tune/NAME")
    if tune.storage is not None and not tune.storage.strip():
        raise ConfigError("tune.storage: empty URL; allowed: null (SQLite under tune.out) or an RDB URL such "
                          "as postgresql://user@host/db")
