"""Validation of a composed config: typed dataclasses, or one line naming the bad field.

It checks unknown keys (including keys added with ``+key=...``), missing mandatory values (``???``),
types, choices, and that every number is finite and inside its documented range
(:data:`dpexp.config.ranges.RANGES`), then the relations between fields (:mod:`dpexp.config.checks`:
durations whole multiples of the step, M symmetric positive definite, the initial state inside the divergence
limits, grids). It never raises anything but :class:`ConfigError`, whatever the plain data given.
"""

from __future__ import annotations

import dataclasses
import re
import types
from functools import cache
from typing import Any, Union, get_args, get_origin, get_type_hints

from omegaconf import MISSING, DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from dpexp.config.components import ACTUATORS, CONTROLLERS, OBSERVERS, SENSOR_CHAIN, load_of
from dpexp.config.ranges import ConfigError, number, show
from dpexp.config.schema import GROUPS, OPTIONAL_GROUPS, Config, NoObserver
from dpexp.numerics.component import ComponentError, load_component


def _text(value: Any, path: str) -> str:
    if not isinstance(value, (str, int, float)) or isinstance(value, bool):
        raise ConfigError(f"{path}: expected a string, got {show(value)}")
    try:
        text = str(value)
        text.encode("utf-8")
    except UnicodeEncodeError:  # e.g. undecodable bytes of a command line
        raise ConfigError(f"{path}: {show(value)} is not valid UTF-8 text") from None
    except ValueError:  # an int beyond Python's digit limit for str()
        raise ConfigError(f"{path}: expected a string, got {show(value)}") from None
    if "\x00" in text:
        raise ConfigError(f"{path}: {show(text)} contains a NUL character")
    return text


def _convert(value: Any, hint: Any, path: str) -> Any:
    """``value`` (plain YAML data) as the schema type ``hint``, or ConfigError naming ``path``."""
    origin, args = get_origin(hint), get_args(hint)
    if origin in (Union, types.UnionType):  # Optional[X], X | None
        return None if value is None else _convert(value, args[0], path)
    if dataclasses.is_dataclass(hint):
        return _build(value, hint, path)
    if hint is Any:
        return value
    if hint in (int, float):
        return number(value, path, hint)
    if hint is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{path}: expected true or false, got {show(value)}")
        return value
    if hint is str:
        return _text(value, path)
    if origin is list:
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{path}: expected a list, got {show(value)}")
        return [_convert(v, args[0], f"{path}[{i}]") for i, v in enumerate(value)]
    if origin is dict:
        if not isinstance(value, dict):
            raise ConfigError(f"{path}: expected a mapping, got {show(value)}")
        return {str(k): _convert(v, args[1], f"{path}.{k}") for k, v in value.items()}
    raise ConfigError(f"{path}: schema type {hint} is not supported")


def _build(node: Any, schema: type, path: str) -> Any:
    """The dataclass ``schema`` from a plain mapping: unknown keys, missing values and types checked."""
    fields = {f.name: f for f in dataclasses.fields(schema)}
    if not isinstance(node, dict):
        raise ConfigError(f"{path}: expected a mapping with keys {', '.join(fields)}, got {show(node)}")
    for key in node:
        if key not in fields:
            raise ConfigError(f"{path}.{key}: unknown key; allowed: {', '.join(fields)}")
    hints = _hints(schema)
    values = {}
    for name, f in fields.items():
        if name not in node:
            if f.default is MISSING or (f.default is dataclasses.MISSING
                                        and f.default_factory is dataclasses.MISSING):
                raise ConfigError(f"{path}.{name}: missing mandatory value")
            continue
        if isinstance(node[name], str) and node[name] == "???":
            raise ConfigError(f"{path}.{name}: missing mandatory value")
        values[name] = _convert(node[name], hints[name], f"{path}.{name}")
    return schema(**values)


@cache
def _hints(schema: type) -> dict[str, Any]:
    return get_type_hints(schema)


def _plain(cfg: Any) -> dict:
    """A DictConfig resolved to plain data (interpolation errors as ConfigError), without ``hydra``."""
    if isinstance(cfg, DictConfig):
        try:
            cfg = OmegaConf.to_container(cfg, resolve=True, throw_on_missing=False)
        except OmegaConfBaseException as err:
            key = getattr(err, "full_key", "") or "config"
            raise ConfigError(f"{key}: {str(err).splitlines()[0]}") from None
    if not isinstance(cfg, dict):
        raise ConfigError(f"config: expected a mapping of config groups, got {show(cfg)}")
    return {k: v for k, v in cfg.items() if k != "hydra"}


def validate(cfg: DictConfig | dict) -> Config:
    """Validate a composed config and return it typed.

    Parameters
    ----------
    cfg : DictConfig or dict
        The composed job config (a ``hydra`` node is ignored), or the same as plain data.

    Returns
    -------
    Config
        Dataclasses with the values as in YAML (degrees and kN stay as written).

    Raises
    ------
    ConfigError
        One line naming the first bad field and what is allowed (never any other exception).
    """
    from dpexp.config.checks import check_values

    cfg = _plain(cfg)
    allowed = [*GROUPS, "controller", *OPTIONAL_GROUPS, "loads", "actuators", "observer", "objective"]
    for key in cfg:
        if key not in allowed:
            raise ConfigError(f"{key}: unknown key; allowed: {', '.join(allowed)}")
    parts = {}
    for group, schema in GROUPS.items():
        if group not in cfg:
            raise ConfigError(f"{group}: missing config group")
        parts[group] = _build_entry(cfg[group], group) if group in ROLE_GROUPS else \
            _build(cfg[group], schema, group)
    parts["controller"] = _build_entry(cfg.get("controller"), "controller")
    parts["loads"] = _build_loads(cfg.get("loads"))
    parts["actuators"] = _build_entry(cfg.get("actuators", {"name": "ideal"}), "actuators")
    parts["observer"] = _build_entry(cfg.get("observer", {"name": "none"}), "observer")
    for group, schema in OPTIONAL_GROUPS.items():
        if cfg.get(group) is not None:
            parts[group] = _build(cfg[group], schema, group)
    if cfg.get("objective") is not None:  # its metric is checked by dpexp.apps.tune_objective
        parts["objective"] = _text(cfg["objective"], "objective")
    typed = Config(**parts)
    check_values(typed)
    return typed


ROLE_GROUPS = {"controller": ("law", CONTROLLERS), "actuators": ("actuator", ACTUATORS),
               "observer": ("observer", {"none": "", **OBSERVERS}),
               "sensors": ("sensor", {"chain": SENSOR_CHAIN})}


def _build_entry(node: Any, group: str) -> Any:
    """A ``controller``, ``actuators``, ``observer`` or ``sensors`` entry as the schema of the component it
    names (its ``component``, else the built-in option ``name``; any sensors entry without one: the
    built-in chain), or ConfigError."""
    role, builtins = ROLE_GROUPS[group]
    if not isinstance(node, dict):
        raise ConfigError(f"{group}: expected a mapping with keys name, component and the {role}'s own, "
                          f"got {show(node)}")
    name, spec = (_text(node[k], f"{group}.{k}") if node.get(k) is not None else None
                  for k in ("name", "component"))
    if spec is not None and not spec.strip():
        example = next(iter(builtins.values()))
        raise ConfigError(f"{group}.component: empty; allowed: a module such as {example} or the path of a "
                          ".py file")
    if group == "observer" and not spec and name == "none":
        return _build(node, NoObserver, group)
    if group == "sensors" and not spec:  # any name: the built-in chain, as its YAML sets it up
        spec = SENSOR_CHAIN
    if not spec and name not in builtins:
        raise ConfigError(f"{group}.name: {show(name)} is not allowed; allowed: {', '.join(builtins)}, or a "
                          f"{role} of your own named by {group}.component (README, 'Your own control law')")
    try:
        comp = load_component(spec or builtins[name], role, f"{group}.component")
    except ComponentError as err:
        raise ConfigError(str(err)) from None
    if node.get("velocity") is True:  # YAML's true: the true velocity (FEEDS)
        node = {**node, "velocity": "true"}
    return _build(node, comp.schema, group)


BUILT_IN_PARTS = ("bias", "drift", "wind", "current", "crossflow")  # logged d parts of dpexp.physics.loads


def _build_loads(loads: Any) -> dict[str, Any]:
    """The extra loads, name -> the schema of its component (dpexp.config.components), or ConfigError."""
    if loads is None:
        return {}
    if not isinstance(loads, dict):
        raise ConfigError(f"loads: expected a mapping of load names to entries, got {show(loads)}")
    out = {}
    for name, entry in loads.items():
        if not (isinstance(name, str) and re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name)) \
                or name in BUILT_IN_PARTS:
            raise ConfigError(f"loads.{name}: not allowed as a load name; allowed: a Python identifier other "
                              f"than {', '.join(BUILT_IN_PARTS)}")
        if not isinstance(entry, dict) or not isinstance(entry.get("component"), str):
            raise ConfigError(f"loads.{name}.component: missing; allowed: the path of a .py file or a module "
                              "name (README, 'Your own control law': the same contract, ROLE = 'load')")
        try:
            comp = load_of(name, {"component": _text(entry["component"], f"loads.{name}.component")})
        except ComponentError as err:
            raise ConfigError(str(err)) from None
        out[name] = _build({"name": name, **entry}, comp.schema, f"loads.{name}")
    return out


def allowed_keys(path: str, controller: str = "proposed") -> list[str]:
    """The keys the schema allows beside ``path`` (a dotted key), for error messages; ``controller`` is
    the chosen law (its schema decides the controller keys; a law not built in gives the proposed
    law's)."""
    parts = path.split(".")[:-1]
    if not parts:
        return [*GROUPS, "controller", *OPTIONAL_GROUPS, "loads", "actuators", "observer", "objective"]
    spec = CONTROLLERS.get(controller, CONTROLLERS["proposed"]) if isinstance(controller, str) \
        else CONTROLLERS["proposed"]
    law = load_component(spec).schema
    schema: Any = GROUPS.get(parts[0]) or OPTIONAL_GROUPS.get(parts[0]) or law
    for part in parts[1:]:
        hints = get_type_hints(schema)
        if part not in hints or not dataclasses.is_dataclass(hints[part]):
            return []
        schema = hints[part]
    return [f.name for f in dataclasses.fields(schema)]
