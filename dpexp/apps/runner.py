"""The run: validated config -> wave field -> numeric problem -> engine -> signals and metrics -> files."""

from __future__ import annotations

import json
from contextlib import contextmanager
from dataclasses import replace
from functools import lru_cache
from pathlib import Path

import numpy as np
from omegaconf import DictConfig

from dpexp.config.components import law_of
from dpexp.config.schema import Config
from dpexp.config.validation import validate
from dpexp.core import engine as eng
from dpexp.core.metrics import UNITS as METRIC_UNITS
from dpexp.core.metrics import compute_metrics
from dpexp.core.problem import Problem, build_problem
from dpexp.core.signals import constants, units
from dpexp.io.store import DEFAULT_COMPRESSION, RunResult, config_text, write_metrics, write_run
from dpexp.numerics.layout import STATE


def wave_field(cfg: Config):
    """The run's wave field and a description of the model behind it (or (None, "none")).

    With ``ship.hydro_file`` the RAO and drift tables come from that MSS vessel file or dpexp hydro file
    (its heading defects corrected; :func:`hydro_db`); without it, from the built-in approximation of
    dpexp.physics.wave_response. The components are drawn from sim.seed's wave stream. Fields are
    cached per (waves, ship, seed): the points of a gain grid share one.
    """
    w, ship = cfg.sea.waves, cfg.ship
    if not w.enabled:
        return None, "none"
    sha = hydro_db(ship.hydro_file).sha256 if ship.hydro_file else None  # a file changed in place: new field
    key = (repr(w), ship.Lpp, ship.B, ship.T, ship.hydro_file, sha, cfg.sim.seed)
    if key not in _FIELDS:
        if len(_FIELDS) >= 16:
            _FIELDS.pop(next(iter(_FIELDS)))
        _FIELDS[key] = _draw_wave_field(w, ship, cfg.sim.seed)
    return _FIELDS[key]


_FIELDS: dict[tuple, tuple] = {}


def _draw_wave_field(w, ship, seed: int):
    from dpexp.physics.waves import draw_components

    _, _, rng = eng.noise_streams(seed)
    comps = draw_components(w.hs, w.omega_p, np.deg2rad(w.direction), rng, n_freq=w.n_freq, n_dir=w.n_dir,
                            spreading_s=w.spreading_s, spread=w.spread, alpha=w.alpha, gamma=w.gamma,
                            cutoff=w.cutoff)
    if ship.hydro_file:
        from dpexp.physics.wave_field import wave_field_from_hydro

        field = wave_field_from_hydro(hydro_db(ship.hydro_file), comps, rao_method=w.rao_method,
                                      drift_method=w.drift_method, heading_step_deg=w.heading_step,
                                      newman=w.newman)
    else:
        from dpexp.physics.wave_response import builtin_wave_field

        field = builtin_wave_field(comps, ship.Lpp, ship.B, ship.T, heading_step_deg=w.heading_step,
                                   newman=w.newman)
    return field, field.model


def hydro_db(path: str):
    """The corrected hydrodynamic database of a ``ship.hydro_file`` (dpexp.io.vessel_file.load_hydro: an
    MSS vessel .mat file with its *ABC.mat fit, a dpexp .h5 hydro file, or ``dpexp:NAME``, a vessel
    shipped with dpexp), cached per version of the files (path, inode, size, mtime and ctime: a file
    rewritten in place at the same path is read again).

    Raises
    ------
    ConfigError
        One line naming ``ship.hydro_file`` and the cause, for a missing, unreadable, damaged or
        inconsistent file (never a scipy, h5py or OS error).
    """
    from dpexp.config.validation import ConfigError
    from dpexp.physics.mss_file import abc_sibling, stat_key
    from dpexp.physics.vessel_data import resolve_hydro_file

    try:
        p = resolve_hydro_file(path)
        abc = abc_sibling(p)
        fit = stat_key(abc) if p.suffix == ".mat" and abc.exists() else None
        return _load_hydro(str(p), stat_key(p), fit)
    except FileNotFoundError:
        raise ConfigError(f"ship.hydro_file: {path}: no such file") from None
    except ValueError as err:  # HydroFileError: one line naming the file and the field
        raise ConfigError(f"ship.hydro_file: {err}") from None
    except OSError as err:
        raise ConfigError(f"ship.hydro_file: {path}: cannot be read ({err.strerror or err})") from None
    except Exception as err:  # noqa: BLE001 - a hostile file must not end in a traceback
        raise ConfigError(f"ship.hydro_file: {path}: not a usable MSS vessel or dpexp hydro file "
                          f"({type(err).__name__}: {str(err)[:160]})") from None


def _inputs(ship, prob: Problem | None = None) -> dict[str, str]:
    """The input files a run of ``ship`` read, path -> sha256 as loaded
    (dpexp.physics.mss_file.input_hashes), and the source of every component of ``prob`` loaded from a
    user's file (law, loads, actuator stage, observer, sensor chain): a rerun after an edit of one is
    not a reuse."""
    from dpexp.physics.mss_file import input_hashes

    files = input_hashes(hydro_db(ship.hydro_file), ship.hydro_file, ship.fluid_memory) if ship.hydro_file \
        else {}
    if prob is not None:
        for comp in (prob.law.component, *prob.loads.components, prob.actuator.component,
                     *([prob.observer.component] if not prob.observer.none else []), prob.sensor.component):
            if comp.spec.endswith(".py"):  # the file the config names (one of the same content may be
                files[str(Path(comp.spec).expanduser().resolve())] = comp.digest  # the module loaded)
    return files


@lru_cache(maxsize=4)
def _load_hydro(path: str, key: tuple, abc_key: tuple | None):
    """load_hydro(path), cached by the files' :func:`dpexp.physics.mss_file.stat_key` (``key``,
    ``abc_key``)."""
    from dpexp.io.vessel_file import load_hydro

    return load_hydro(path)


def signals(cfg: Config, prob: Problem, named: dict) -> dict[str, np.ndarray]:
    """The signals a run writes: the engine's named signals (dpexp.core.signals) less the parts the run
    does not model, the law's constants, the ship's M and D (3x3) and the wave components."""
    absent = {"disturbance_parts/bias": not cfg.sea.bias.enabled,
              "disturbance_parts/drift": prob.waves is None, "eta_wf": prob.waves is None,
              "disturbance_parts/crossflow": not cfg.ship.crossflow}
    sig = {name: data for name, data in named.items() if not absent.get(name, False)}
    sig.update(constants(prob))
    sig["ship/M"], sig["ship/D"] = np.asarray(cfg.ship.M, dtype=float), np.asarray(cfg.ship.D, dtype=float)
    if prob.waves is not None:
        c = prob.waves.components
        for name in ("omega", "direction", "amplitude", "phase"):
            sig[f"waves/{name}"] = np.asarray(getattr(c, name))
    return sig


def _ship_matrices(cfg: Config) -> Config:
    """M and D from the hydro file when ``ship.matrices`` asks for MSS's low-frequency or DP-block
    values (dpexp.physics.hydro.lf_matrices); otherwise the config's own."""
    ship = cfg.ship
    if ship.matrices == "config":
        return cfg
    from dpexp.physics.hydro import DOF3, lf_matrices

    db = hydro_db(ship.hydro_file)
    if ship.matrices == "memory":  # M = MRB + A(w_max), D = Bv: the potential damping is in the memory
        M, _ = lf_matrices(db, "dp_block", "dp_block")
        D = db.Bv[np.ix_(DOF3, DOF3)]
    else:
        M, D = lf_matrices(db, ship.matrices, ship.matrices)
    return replace(cfg, ship=replace(ship, M=M.tolist(), D=D.tolist(), matrices="config"))


def effective(cfg: Config) -> Config:
    """The config as simulated: M, D per ``ship.matrices``; the gain scale factors applied (K1 *
    K1_scale, ...) and set to 1."""
    cfg = _ship_matrices(cfg)
    return replace(cfg, controller=law_of(cfg.controller).resolve(cfg.controller))


def prepare(cfg: Config) -> tuple[Config, Problem]:
    """The config as simulated (:func:`effective`) and its numeric problem, wave field drawn."""
    cfg = effective(cfg)
    field, model = wave_field(cfg)
    memory = hydro_db(cfg.ship.hydro_file).fluid_memory if cfg.ship.fluid_memory else None
    return cfg, build_problem(cfg, field, model, memory)


def finish(cfg: Config, prob: Problem, traj: eng.Trajectory, resolved: str = "",
           overrides: list[str] | None = None) -> RunResult:
    """Signals, metrics and provenance of an integrated problem."""
    law = prob.law
    metrics = compute_metrics(traj.acc, traj.steps, prob.dt, traj.status)
    metrics.update(law.component.metrics(STATE.get(traj.x, "law", law=law.x0.shape[0]), law.tails))
    metrics.update(actuator_metrics(prob, traj))
    attrs = {"wave_model": prob.wave_model, "controller": cfg.controller.name, "ship": cfg.ship.name,
             "sea": cfg.sea.name, "sensors": cfg.sensors.name, "steps": str(traj.steps),
             "M": json.dumps(cfg.ship.M), "D": json.dumps(cfg.ship.D),
             "inputs": json.dumps(_inputs(cfg.ship, prob), sort_keys=True)}
    sig = signals(cfg, prob, traj.signals)
    return RunResult(sig, units(prob), traj.status, metrics, resolved, list(overrides or []), cfg.sim.seed,
                     attrs, [name for name in sig if name not in traj.signals])


def actuator_metrics(prob: Problem, traj: eng.Trajectory) -> dict[str, float]:
    """The actuator stage's metrics: its ``metrics`` of its final state, and its PEAKS (the maximum of
    a logged signal over the samples; NaN without samples, e.g. a streamed run, whose sink gives them)."""
    act = prob.actuator
    if act.ideal:
        return {}
    out = act.component.metrics(traj.x[traj.x.shape[0] - act.x0.shape[0]:], act.tails)
    for name, sig in getattr(act.component.module, "PEAKS", {}).items():
        data = traj.signals.get(f"actuators/{sig}")
        out[name] = float(np.max(data)) if data is not None and data.size else float("nan")
    return out


@contextmanager
def _progress(n_steps: int, on: bool):
    """A progress callback for engine.integrate (a tqdm bar when ``on``), or None."""
    if not on:
        yield None
        return
    from tqdm import tqdm

    with tqdm(total=n_steps, unit="step", delay=2.0, leave=False, desc="dpexp run") as bar:
        yield lambda n: bar.update(n - bar.n)


def simulate_config(cfg: Config, resolved: str = "", overrides: list[str] | None = None,
                    progress: bool = False) -> RunResult:
    """Simulate one validated config in memory (refused by dpexp.config.budget if it cannot fit)."""
    from dpexp.config.budget import check_resources

    check_resources([(cfg, 1)], streamed=False)
    cfg, prob = prepare(cfg)
    with _progress(prob.n_steps, progress) as bar:
        traj = eng.integrate(prob, bar)
    return finish(cfg, prob, traj, resolved, overrides)


def write_result(run_dir: Path, result: RunResult, compression: str = DEFAULT_COMPRESSION) -> None:
    """run.h5 and metrics.json of one run (both atomic). If metrics.json cannot be written, the run.h5
    just written is removed again, so a run is either whole or not there; the error is raised."""
    write_run(run_dir / "run.h5", result, compression)
    units = {k: METRIC_UNITS.get(k, "") for k in result.metrics}
    try:
        write_metrics(run_dir / "metrics.json", result.metrics, units, result.status, result.overrides)
    except BaseException:
        (run_dir / "run.h5").unlink(missing_ok=True)
        raise


def run_job(cfg: DictConfig, run_dir: Path, overrides: list[str], progress: bool,
            resolved: str | None = None) -> RunResult:
    """Validate, simulate and write run.h5 and metrics.json into ``run_dir``; ``resolved`` is the
    config's text (dpexp.io.store.config_text) when the caller has it already."""
    from dpexp.config.budget import streams

    typed = validate(cfg)
    resolved = config_text(cfg) if resolved is None else resolved
    if not streams(typed):
        result = simulate_config(typed, resolved, overrides, progress)
        write_result(run_dir, result, typed.store.compression)
        return result
    from dpexp.apps.stream import run_streamed  # a long log: written block by block, bounded memory

    with _progress(int(round(typed.sim.duration / typed.sim.dt)), progress) as bar:
        result = run_streamed(typed, run_dir / "run.h5", resolved, overrides, bar)
    units = {k: METRIC_UNITS.get(k, "") for k in result.metrics}
    write_metrics(run_dir / "metrics.json", result.metrics, units, result.status, result.overrides)
    return result
