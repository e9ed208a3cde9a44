"""Dataclass schemas of every config group (the documented range of every number in them,
:data:`RANGES`, is in :mod:`dpexp.config.ranges`); validation is in :mod:`dpexp.config.validation` and
:mod:`dpexp.config.checks`."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Optional

from omegaconf import MISSING

from dpexp.physics.ideal_actuator import Config as IdealActuatorConfig
from dpexp.physics.sensors import Config as SensorsConfig
from dpexp.physics.wind import BLENDERMANN


@dataclass
class WindAreas:
    """Projected wind areas of a ship (Blendermann 1994)."""

    AF: float = MISSING  # m^2, frontal projected area
    AL: float = MISSING  # m^2, lateral projected area
    sL: float = 0.0  # m, centroid of AL forward of midships
    Loa: float = MISSING  # m, length overall
    vessel_type: str = "offshore_supply"


@dataclass
class ThrusterConfig:
    """One thruster of a ship's layout (``ship.thrusters``; dpexp.numerics.component.Thruster in SI)."""

    type: str = MISSING  # tunnel (force along +y) | main (along +x) | azimuth (along its angle)
    x: float = MISSING  # m, forward of the body origin
    y: float = 0.0  # m, to starboard
    thrust_max: float = MISSING  # kN
    n_max: float = MISSING  # rpm, maximum propeller speed
    K: float = MISSING  # N/rpm^2: thrust = K |n| n (Fossen 2021, sec. 11.2)
    T_n: float = 1.0  # s, propeller-speed time constant
    angle_min: float = -180.0  # deg (azimuth); angle_max - angle_min = 360: full rotation
    angle_max: float = 180.0  # deg (azimuth)
    rate: float = 12.0  # deg/s, turning rate (azimuth): 2 rpm, a typical slewing speed (a dpexp estimate)
    angle0: float = 0.0  # deg, initial angle (azimuth), from the bow towards starboard


THRUSTER_TYPES = ("tunnel", "main", "azimuth")


@dataclass
class ShipConfig:
    """A ship: main dimensions and its low-frequency 3-DOF model (M, D)."""

    name: str = MISSING
    description: str = ""
    Lpp: float = MISSING
    B: float = MISSING
    T: float = MISSING
    mass: float = MISSING
    M: list[Any] = MISSING  # 3x3, kg, kg m, kg m^2
    D: list[Any] = MISSING  # 3x3, N s/m, N s, N m s
    hydro_file: Optional[str] = None  # noqa: UP045 (OmegaConf needs Optional)
    matrices: str = "config"  # config: M, D as written | lf | dp_block | memory: from hydro_file
    fluid_memory: bool = False  # radiation memory from hydro_file's *ABC.mat fit (needs hydro_file)
    crossflow: bool = False  # quadratic cross-flow drag of the relative velocity (Fossen 2021, sec. 6.7)
    crossflow_cd: float = 0.7  # Hoerner's 2-D cross-flow coefficient at B/2T
    wind: WindAreas = field(default_factory=WindAreas)
    thrusters: list[ThrusterConfig] = field(default_factory=list)  # the layout (actuators=thrusters)


@dataclass
class WavesConfig:
    """JONSWAP sea and its MSS-style component draw (README physics)."""

    enabled: bool = False
    hs: float = 0.0  # m
    omega_p: float = 1.0  # rad/s
    direction: float = 0.0  # deg, mean direction of propagation (towards)
    alpha: str = "mss"  # mss (5/16, today's MSS) | paper (0.2, the MSS of the paper's time)
    gamma: Optional[float] = None  # noqa: UP045 - None: the DNV rule
    n_freq: int = 20
    n_dir: int = 10
    spreading_s: int = 2
    spread: bool = True
    cutoff: str = "corrected"  # mss | corrected | none
    rao_method: str = "complex"  # complex | mss
    drift_method: str = "interp"  # interp | mss_floor
    newman: bool = False  # slowly varying drift (Newman's approximation) instead of the mean drift
    heading_step: float = 1.0  # deg, grid of the precomputed relative-heading tables


@dataclass
class CurrentConfig:
    speed: float = 0.0  # m/s
    direction: float = 0.0  # deg, direction the current flows towards


@dataclass
class WindConfig:
    speed: float = 0.0  # m/s
    direction: float = 0.0  # deg
    convention: str = "towards"  # towards | from


@dataclass
class BiasConfig:
    enabled: bool = False
    b0: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])  # kN, kN, kN m
    T: list[float] = field(default_factory=lambda: [1000.0, 1000.0, 1000.0])  # s
    std: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])  # kN, kN, kN m


@dataclass
class SeaConfig:
    name: str = MISSING
    waves: WavesConfig = field(default_factory=WavesConfig)
    current: CurrentConfig = field(default_factory=CurrentConfig)
    wind: WindConfig = field(default_factory=WindConfig)
    bias: BiasConfig = field(default_factory=BiasConfig)


@dataclass
class SimConfig:
    duration: float = MISSING
    dt: float = MISSING
    log_dt: float = MISSING
    seed: int = 0
    eta0: list[float] = MISSING  # m, m, deg
    nu0: list[float] = MISSING  # m/s, m/s, deg/s
    eta_d: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    settle_band: list[float] = field(default_factory=lambda: [3.0, 3.0, 1.0])
    max_position: float = 1.0e4
    max_velocity: float = 50.0
    progress: str = "auto"
    batch: Any = "auto"  # points per lockstep batch (dpexp.core.batch): auto | off | a number


@dataclass
class PathsConfig:
    runs: str = "runs"


@dataclass
class StoreConfig:
    """How run files are written: ``compression`` gzip (the default: shuffled deflate, about 2.7x
    smaller) | lzf (h5py's own filter: h5py readers only) | none (contiguous, raw); dpexp.io.store."""

    compression: str = "gzip"


@dataclass
class GridConfig:
    """A batched gain grid run inside one job: ``params`` maps config keys to lists of values."""

    name: str = MISSING
    params: dict[str, list[Any]] = MISSING
    mode: str = "product"  # product | zip


@dataclass
class CapabilityConfig:
    """A DP capability study (``capability=default``; dpexp.physics.capability, README physics)."""

    directions: list[float] = field(default_factory=lambda: [10.0 * k for k in range(36)])  # deg, from
    seeds: int = 3  # time-domain runs per direction and level (dynamic part)
    duration: float = 1800.0  # s, one time-domain run
    # s, discarded before the criteria are read; null: 600 s, or half the duration when that is shorter
    transient: Optional[float] = None  # noqa: UP045
    max_excursion: float = 5.0  # m, largest allowed position excursion (radius)
    max_heading: float = 3.0  # deg, largest allowed heading deviation
    out: str = "runs/capability"
    levels: str = "dnv_st_0111"  # the environment scale (dpexp.physics.capability.scale.SCALES)
    gusts: bool = False  # wind gusts in the time-domain runs (dpexp has no gust model yet: false only)
    dynamic_factor: float = 1.25  # on the static loads (DNV-ST-0111 [3.2.2], Level 1)
    tol: float = 0.1  # levels: the dynamic bisection stops when its bracket is this narrow
    drift: str = "newman"  # wave drift of the time-domain runs: newman (slowly varying) | mean


@dataclass
class TuneConfig:
    """An Optuna study (``dpexp tune``; dpexp.apps.tune_main): its search space, objectives and constraints
    are checked by dpexp.apps.tune_space and dpexp.apps.tune_objective against the composed config."""

    study: str = MISSING  # the study's name in its storage
    params: dict[str, Any] = MISSING  # config key -> {low, high, log, step, type} or {choices: [...]}
    objectives: list[Any] = MISSING  # [{metric, direction, target}], one for a single-objective study
    constraints: list[Any] = field(default_factory=list)  # [{metric, max | min}]: violated = infeasible
    n_trials: int = 64  # the study's total: finished trials (complete, pruned, failed) counted
    batch: int = 8  # trials asked at once and run side by side (dpexp.apps.batch.run_many)
    sampler: str = "auto"  # auto (tpe, nsga2 for several objectives) | tpe | nsga2 | random
    seed: int = 0  # the sampler's seed (with the number of trials so far: reproducible after a resume)
    seeds: int = 1  # runs per trial, sim.seed + 0, 1, ...; their metrics averaged
    out: str = "${paths.runs}/tune/${tune.study}"  # trials/, trials.csv, best.yaml, the figures, study.db
    storage: Optional[str] = None  # noqa: UP045 - an Optuna RDB URL; null: sqlite:///<out>/study.db
    stale_after: float = 3600.0  # s: a trial of another machine still running this long is taken as lost


@dataclass(kw_only=True)
class NoObserver:
    """``observer=none`` (the default): no observer; a law is fed the paper's signals."""

    name: str = "none"
    component: str = ""


@dataclass
class Config:
    """The whole run configuration, typed and validated."""

    ship: ShipConfig
    sea: SeaConfig
    sensors: Any  # the schema of the sensor chain's component: SensorsConfig for the built-in one
    controller: Any  # the schema of the law's component (dpexp.config.components), e.g. ProposedConfig
    sim: SimConfig
    paths: PathsConfig
    store: StoreConfig
    grid: Optional[GridConfig] = None  # noqa: UP045
    capability: Optional[CapabilityConfig] = None  # noqa: UP045
    tune: Optional[TuneConfig] = None  # noqa: UP045
    objective: Optional[str] = None  # noqa: UP045 - a metric the Hydra job returns (dpexp run objective=...)
    loads: dict[str, Any] = field(default_factory=dict)  # extra loads: name -> its component's schema
    actuators: Any = field(default_factory=IdealActuatorConfig)  # its component's schema
    observer: Any = field(default_factory=NoObserver)  # NoObserver, or its component's schema


GROUPS: dict[str, type] = {
    "ship": ShipConfig,
    "sea": SeaConfig,
    "sensors": SensorsConfig,
    "sim": SimConfig,
    "paths": PathsConfig,
    "store": StoreConfig,
}
CHOICES: dict[str, tuple[str, ...]] = {
    "sea.wind.convention": ("towards", "from"),
    "ship.wind.vessel_type": tuple(BLENDERMANN),
    "sim.progress": ("auto", "on", "off"),
    "ship.matrices": ("config", "lf", "dp_block", "memory"),
    "store.compression": ("gzip", "lzf", "none"),
    "sea.waves.alpha": ("mss", "paper"),
    "sea.waves.cutoff": ("mss", "corrected", "none"),
    "sea.waves.rao_method": ("complex", "mss"),
    "sea.waves.drift_method": ("interp", "mss_floor"),
}
# How runs are made, not what they compute: configs that differ only in these make the same runs
# (dpexp.io.store.same_experiment, the sweep directory's name and job check: dpexp.apps.sweepdir).
EXECUTION_KEYS = ("sim.batch", "sim.progress")
OPTIONAL_GROUPS: dict[str, type] = {"grid": GridConfig, "capability": CapabilityConfig, "tune": TuneConfig}


MAX_GRID_POINTS = 100_000  # points of one grid (each is validated, then run in one process)
