"""Validation of every job of a run or multirun before Hydra starts, so that bad input is one line, exit
code 2, and nothing written.

The jobs are the ones Hydra will run: a multirun's overrides and its sweep file's
``hydra.sweeper.params`` are expanded as Hydra's basic sweeper does (the file's params first, then the
command line; a key given in both takes the command line's value), each job's config is composed, its
value overrides applied by Hydra's own code, its ``${...}`` interpolations resolved, and the result
validated, and so is every grid point. Sweeps without ``-m``, empty sweeps and multiruns of more than
:data:`MAX_JOBS` jobs are refused. Last, the resource budget (:mod:`dpexp.config.budget`) sees every job.
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path

from dpexp.io.faults import OutputError, probe_writable

MAX_JOBS = 10_000  # jobs of one multirun (each is composed and validated here, then run by Hydra)
_OTHER_CONFIG = {"--config-name", "-cn", "--config-path", "-cp", "--config-dir", "-cd"}


class PrecheckError(ValueError):
    """A bad job of the run; ``str(err)`` is one line naming the field and what is allowed."""

    def __init__(self, message: object) -> None:
        super().__init__(" ".join(str(message).splitlines()))


def _composition_error(err: Exception) -> str:
    """One line from a Hydra composition or override error."""
    text = str(err).strip()
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    if getattr(err, "full_key", None) and lines:  # an OmegaConf error, e.g. a bad ${...}
        return f"{err.full_key}: {lines[0]}"
    if "Could not find '" in text and "Available options" in text:
        group = text.split("Could not find '")[1].split("'")[0]
        name, _, choice = group.rpartition("/")
        start = next(i for i, ln in enumerate(lines) if ln.startswith("Available")) + 1
        opts = list(itertools.takewhile(lambda ln: not ln.startswith("Config search path"), lines[start:]))
        where = _looked_in(lines, name)
        return f"{name}: '{choice}' is not a known option of {where}; allowed: {', '.join(opts)}"
    if isinstance(getattr(err, "override", None), str):  # hydra.errors.OverrideParseException
        key, _, value = err.override.partition("=")
        detail = [ln for ln in lines if not ln.startswith(("Error parsing", "See https"))] or lines
        if "empty choice" in text:
            return f"{key.lstrip('+~')}: '{value}' is an empty sweep; allowed: one or more values"
        return f"{key.lstrip('+~')}: '{value}' cannot be parsed ({detail[0]}; see Hydra's override grammar)"
    if text.startswith("Could not override") and text.count("'") >= 2:
        from dpexp.config.validation import allowed_keys

        key = text.split("'")[1]
        hint = " (a load is added with +loads=NAME)" if key.split(".")[0] == "loads" else ""
        return f"{key}: unknown key; allowed: {', '.join(allowed_keys(key)) or 'see dpexp/conf'}{hint}"
    return "; ".join(lines[:2]) or type(err).__name__


def _looked_in(lines: list[str], group: str) -> str:
    """The group's folders on the search path of a Hydra error (its ``provider=..., path=file://...``
    lines): dpexp's own configs, then ``./conf`` and ``$DPEXP_CONF_PATH`` (hydra_plugins.dpexp_searchpath)
    and any ``hydra.searchpath``."""
    dirs = [ln.split("path=file://", 1)[1] for ln in lines if "path=file://" in ln]
    return " or ".join(f"{d.rstrip('/')}/{group}" for d in dirs) or "dpexp's configs"


def _parser():
    """Hydra's override parser with a config loader of dpexp's configs (for ``glob(...)`` of groups)."""
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra
    from hydra.core.override_parser.overrides_parser import OverridesParser

    from dpexp.apps.api import CONF_DIR

    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        loader = GlobalHydra.instance().config_loader()
    return OverridesParser.create(config_loader=loader)


def _sweeper_params(fixed: list[str]) -> list[str]:
    """hydra.sweeper.params of the composed config (e.g. from +sweep=NAME) as override strings."""
    from dpexp.apps.api import compose

    params = compose(fixed, return_hydra_config=True).hydra.sweeper.get("params") or {}
    return [f"{k}={v}" for k, v in params.items()]


def _check_sweeps(parsed: list) -> None:
    """Sweeps that Hydra's basic sweeper cannot run, that give no job, or more than MAX_JOBS jobs."""
    sizes: dict[str, int] = {}
    for o in parsed:
        key, text = o.get_key_element(), (o.input_line or "").partition("=")[2]
        if not o.is_sweep_override():
            sizes.pop(key, None)  # a plain value after a sweep of the same key replaces it
            continue
        if o.is_hydra_override():
            raise PrecheckError(f"{key}: '{text}' sweeps over Hydra's own configuration, which Hydra "
                                "does not support; allowed: one value")
        if not o.is_discrete_sweep():
            raise PrecheckError(f"{key}: '{text}' is not supported by the basic sweeper; allowed: a,b,c, "
                                "choice(a,b), range(start,stop,step) or glob(...)")
        try:
            n = sum(1 for _ in itertools.islice(o.sweep_string_iterator(), MAX_JOBS + 1))
        except Exception as err:  # noqa: BLE001 - e.g. range(0,1,0): Hydra's own error, as one line
            raise PrecheckError(f"{key}: '{text}' is not a valid sweep ({err})") from None
        if n == 0:
            raise PrecheckError(f"{key}: '{text}' is an empty sweep; allowed: one or more values")
        sizes[key] = n
    if math.prod(sizes.values()) > MAX_JOBS:
        key = max(sizes, key=sizes.__getitem__)
        raise PrecheckError(f"{key}: the multirun would have more than {MAX_JOBS} jobs; allowed: at most "
                            f"{MAX_JOBS} in one multirun (split it into several)")


def _expand(overrides: list[str], parser=None) -> list[list[str]]:
    """Every job of a multirun as Hydra's basic sweeper makes them (BasicSweeper.sweep: the sweep file's
    params, then the command line; split_arguments keeps one entry per key, the last value winning)."""
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper

    parser = parser or _parser()
    parsed = parser.parse_overrides(overrides)
    fixed = [o.input_line for o in parsed if not o.is_sweep_override()]
    parsed = parser.parse_overrides([*_sweeper_params(fixed), *overrides])
    _check_sweeps(parsed)
    batches = BasicSweeper.split_arguments(parsed, None)
    return [list(job) for batch in batches for job in batch]


def _no_sweeps(parsed: list) -> None:
    """A sweep in a single run: Hydra would stop with its own message; this one says to add -m."""
    for o in parsed:
        if o.is_sweep_override():
            key, text = o.get_key_element(), (o.input_line or "").partition("=")[2]
            raise PrecheckError(f"{key}: '{text}' is a sweep, which needs -m (dpexp run -m ...); allowed "
                                "without -m: one value (a list is written [a,b], a string with commas 'a,b')")


def _check_hydro(cfg) -> None:
    """An MSS hydro file must load (dpexp.apps.runner's cache keeps it for the run) and, for fluid memory,
    have its *ABC.mat fit."""
    ship = cfg.ship
    if not ship.hydro_file:
        return
    from dpexp.apps.runner import hydro_db
    from dpexp.config.validation import ConfigError

    try:
        db = hydro_db(ship.hydro_file)
    except ConfigError as err:  # hydro_db's own line names the file and the cause
        raise PrecheckError(str(err)) from None
    except Exception as err:  # noqa: BLE001 - any reader error means: not an MSS vessel file
        raise PrecheckError(f"ship.hydro_file: {ship.hydro_file} is not an MSS vessel file "
                            f"({type(err).__name__}: {err})") from None
    if ship.fluid_memory and db.fluid_memory is None:
        raise PrecheckError(f"ship.fluid_memory: no *ABC.mat fit beside {ship.hydro_file}; allowed: false")


def _check_objective(cfg) -> None:
    """``objective`` (the float a job returns to a Hydra sweeper) names metrics, and not with a grid."""
    if cfg.objective is None:
        return
    from dpexp.apps.tune_objective import terms_of

    terms_of(cfg.objective, "objective")  # TuneInputError, a ValueError: one line
    if cfg.grid is not None:
        raise PrecheckError("objective: not with a grid (a job of many runs); allowed: null with grid=...")


def _grid_size(cfg: dict) -> int:
    """Validate every point of the job's grid; the number of points (1 without a grid)."""
    from omegaconf import OmegaConf

    from dpexp.apps.sweep import grid_points
    from dpexp.config.validation import ConfigError, validate

    if cfg.get("grid") is None:
        return 1
    points = grid_points(OmegaConf.create(cfg))
    keys = tuple(cfg["grid"]["params"])
    for _, point in points:
        try:
            validate(point)
        except ConfigError as err:
            text = str(err)
            raise PrecheckError(f"grid.params.{text}" if text.startswith(keys) else text) from None
    return len(points)


def _check_output_dir(full, multirun: bool) -> None:
    """hydra.run.dir (hydra.sweep.dir in a multirun) must not be empty: Hydra would write into the
    working directory."""
    key = "hydra.sweep.dir" if multirun else "hydra.run.dir"
    value = full.hydra.sweep.dir if multirun else full.hydra.run.dir
    if value is None or not str(value).strip():
        raise PrecheckError(f"{key}: empty path; allowed: a directory, e.g. runs/one")


def _check_budget(typed_jobs: list) -> None:
    """The resource budget of every job (dpexp/config/budget.py, when present)."""
    try:
        from dpexp.config.budget import check_resources
    except ModuleNotFoundError as err:
        if err.name != "dpexp.config.budget":
            raise
        return
    check_resources(typed_jobs)  # resource budget: (typed Config, grid points) per job


def plugin_sweeper(overrides: list[str]) -> bool:
    """Whether a sweeper other than Hydra's basic one is chosen (``hydra/sweeper=NAME``): such a plugin
    (an optimiser) decides its jobs as it runs, so they cannot be listed beforehand."""
    return any(o.split("=", 1)[0].lstrip("+") == "hydra/sweeper" and o.split("=", 1)[1:] != ["basic"]
               for o in overrides)


def check_overrides(overrides: list[str], multirun: bool) -> int:
    """Validate every job (and every grid point) the overrides describe; returns the number of jobs.
    With a sweeper plugin (:func:`plugin_sweeper`) only the job of the fixed overrides is validated (the
    plugin's own sweep syntax and ``hydra.sweeper.*`` are its to check), and 1 is returned.

    Raises PrecheckError (one line) on the first bad one, before anything is written.
    """
    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    from dpexp.apps.jobconfig import job_config
    from dpexp.config.validation import ConfigError, validate

    cache: dict = {}
    typed_jobs = []
    try:
        parser = _parser()
        plugin = multirun and plugin_sweeper(overrides)
        if plugin:
            jobs = [[o.input_line for o in parser.parse_overrides(overrides) if not o.is_sweep_override()]]
        elif multirun:
            jobs = _expand(overrides, parser)
        else:
            _no_sweeps(parser.parse_overrides(overrides))
            jobs = [overrides]
        for job in jobs:
            cfg, full = job_config(job, cache, parser)
            if not multirun and not plugin and full.hydra.sweeper.get("params"):
                raise PrecheckError("hydra.sweeper.params: a sweep file (+sweep=NAME) needs -m "
                                    "(dpexp run -m ...); allowed without -m: no sweep file")
            _check_output_dir(full, multirun)
            typed = validate(cfg)
            _check_objective(typed)
            _check_hydro(typed)
            typed_jobs.append((typed, _grid_size(cfg)))
        _check_budget(typed_jobs)
    except ConfigError as err:
        raise PrecheckError(str(err)) from None
    except (HydraException, OmegaConfBaseException) as err:
        raise PrecheckError(_composition_error(err)) from None
    except (KeyError, ValueError) as err:
        if isinstance(err, PrecheckError):
            raise
        raise PrecheckError(str(err).strip("'")) from None
    return len(jobs)


def check_output(args: list[str]) -> None:
    """Before ``dpexp run ARGS`` starts Hydra: raise OutputError (one line naming the key) unless the
    run's directory (``hydra.run.dir``; a multirun's ``hydra.sweep.dir``) can be written. A config
    that does not compose is left to the pre-check, which names the bad override."""
    if any(a.split("=")[0] in _OTHER_CONFIG for a in args):
        return  # another primary config: Hydra's own error, if any, is one line (dpexp.cli.main)
    multirun = "-m" in args or "--multirun" in args
    key = "hydra.sweep.dir" if multirun else "hydra.run.dir"
    overrides = [a for a in args if not a.startswith("-")]
    try:
        from hydra.core.override_parser.overrides_parser import OverridesParser

        from dpexp.apps.api import compose

        fixed = [o.input_line for o in OverridesParser.create().parse_overrides(overrides)
                 if not o.is_sweep_override()]
        hydra = compose(fixed, return_hydra_config=True).hydra
        directory = Path(str(hydra.sweep.dir if multirun else hydra.run.dir))
    except Exception:  # noqa: BLE001 - any composition error is the pre-check's to report
        return
    named = key if any(a.split("=")[0].lstrip("+") == key for a in overrides) else "paths.runs"
    try:
        probe_writable(directory)
    except OSError as err:
        raise OutputError(f"{named}: cannot write {directory}: {err.strerror or err}; choose a "
                          "writable directory") from None
