"""The search space of a study (``tune.params``): config keys (nested as in the config, or dotted) with a
range or a list of choices, checked against the composed config before anything runs, and applied to a
plain config per trial.

A range is ``{low, high}`` with optional ``log: true``, ``step`` and ``type: float | int`` (the key's own
type when not given); ``{choices: [...]}`` (or ``type: categorical``) is a categorical parameter. A bad
entry is a :class:`TuneInputError`: one line naming the field and what is allowed.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from typing import Any

SPEC_KEYS = ("low", "high", "log", "step", "type", "choices")
TYPES = ("float", "int", "categorical")


class TuneInputError(ValueError):
    """Bad input to ``dpexp tune``: one line naming the field and what is allowed (exit code 2)."""


@dataclass(frozen=True)
class Param:
    """One dimension of the search space: a config key and its range or choices."""

    key: str
    kind: str  # float | int | categorical
    low: float | None = None
    high: float | None = None
    log: bool = False
    step: float | None = None
    choices: tuple = ()

    def distribution(self):
        """The Optuna distribution of this parameter."""
        from optuna.distributions import CategoricalDistribution, FloatDistribution, IntDistribution

        if self.kind == "categorical":
            return CategoricalDistribution(list(self.choices))
        if self.kind == "int":
            return IntDistribution(int(self.low), int(self.high), log=self.log, step=int(self.step or 1))
        return FloatDistribution(self.low, self.high, log=self.log, step=self.step)

    def corners(self) -> list:
        """The values that bound what the sampler may give: low and high, or every choice."""
        return list(self.choices) if self.kind == "categorical" else [self.low, self.high]


def lookup(plain: dict, key: str) -> tuple[bool, Any]:
    """(whether the dotted ``key`` is in the plain config, its value)."""
    node: Any = plain
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            return False, None
        node = node[part]
    return True, node


def apply(plain: dict, values: dict[str, Any]) -> dict:
    """A copy of the plain config with the dotted keys of ``values`` set."""
    out = copy.deepcopy(plain)
    for key, value in values.items():
        *parents, leaf = key.split(".")
        node = out
        for part in parents:
            node = node[part]
        node[leaf] = value
    return out


def _number(value: Any, field: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise TuneInputError(f"{field}: {value!r} is not allowed; allowed: a finite number")
    return float(value)


def _kind(spec: dict, current: Any, field: str) -> str:
    """The parameter's type: ``type`` if given (checked against the key's value), else from the value."""
    kind = spec.get("type", "categorical" if "choices" in spec else None)
    if kind is not None and kind not in TYPES:
        raise TuneInputError(f"{field}.type: {kind!r} is not allowed; allowed: {', '.join(TYPES)}")
    if kind == "categorical":
        return kind
    if isinstance(current, bool) or not isinstance(current, (int, float)):
        what = "a list" if isinstance(current, list) else f"a {type(current).__name__}"
        raise TuneInputError(f"{field}: the key's value {current!r} is {what}, not a number; allowed: a "
                             "range over a numeric key (for a list's entries its *_scale factor), or "
                             "choices: [...]")
    if kind == "float" and isinstance(current, int):
        raise TuneInputError(f"{field}.type: float for an integer key; allowed: int")
    return kind or ("int" if isinstance(current, int) else "float")


def _param(key: str, spec: Any, plain: dict) -> Param:
    field = f"tune.params.{key}"
    found, current = lookup(plain, key)
    if not found or key.split(".")[0] in ("tune", "hydra"):
        raise TuneInputError(f"{field}: unknown key; allowed: a key of the run's config such as "
                             "controller.K1_scale")
    if not isinstance(spec, dict):
        raise TuneInputError(f"{field}: {spec!r} is not allowed; allowed: a mapping with keys "
                             f"{', '.join(SPEC_KEYS)}")
    for name in spec:
        if name not in SPEC_KEYS:
            raise TuneInputError(f"{field}.{name}: unknown key; allowed: {', '.join(SPEC_KEYS)}")
    kind = _kind(spec, current, field)
    if kind == "categorical":
        return _categorical(key, spec, field)
    for name in ("low", "high"):
        if name not in spec:
            raise TuneInputError(f"{field}.{name}: missing; allowed: a number (or choices: [...])")
    low, high = _number(spec["low"], f"{field}.low"), _number(spec["high"], f"{field}.high")
    log, step = spec.get("log", False), spec.get("step")
    if not isinstance(log, bool):
        raise TuneInputError(f"{field}.log: {log!r} is not allowed; allowed: true, false")
    if low >= high:
        raise TuneInputError(f"{field}.low: {low:g} >= high {high:g}; allowed: low < high")
    if log and low <= 0:
        raise TuneInputError(f"{field}.low: {low:g} with log: true; allowed: low > 0")
    if step is not None:
        step = _number(step, f"{field}.step")
        if step <= 0 or log:
            raise TuneInputError(f"{field}.step: {step:g} is not allowed; allowed: step > 0, without log")
    if kind == "int" and not (low.is_integer() and high.is_integer() and (step or 1).is_integer()):
        raise TuneInputError(f"{field}: an int parameter's low, high and step; allowed: whole numbers")
    return Param(key, kind, low, high, log, step)


def _categorical(key: str, spec: dict, field: str) -> Param:
    choices = spec.get("choices")
    extra = [k for k in spec if k not in ("choices", "type")]
    if extra:
        raise TuneInputError(f"{field}.{extra[0]}: not with choices; allowed: choices (and type: "
                             "categorical)")
    if not isinstance(choices, list) or not choices:
        raise TuneInputError(f"{field}.choices: {choices!r} is not allowed; allowed: a list of one or more "
                             "values")
    for i, c in enumerate(choices):
        if not (c is None or isinstance(c, (bool, int, float, str))):
            raise TuneInputError(f"{field}.choices[{i}]: {c!r} is not allowed; allowed: a number, a string, "
                                 "true, false or null")
    return Param(key, "categorical", choices=tuple(choices))


def flatten(raw: Any, prefix: str = "") -> dict[str, Any]:
    """``tune.params`` as dotted key -> spec: nested mappings (``controller: {K1_scale: {...}}``, which
    Hydra overrides reach as ``tune.params.controller.K1_scale.low=1``) and dotted keys alike; a mapping
    with any of low, high, choices or type is a spec."""
    if not isinstance(raw, dict) or not raw:
        where = f"tune.params.{prefix}" if prefix else "tune.params"
        raise TuneInputError(f"{where}: {raw!r} is not allowed; allowed: a mapping of config keys to ranges, "
                             "e.g. controller: {K1_scale: {low: 0.5, high: 4}}")
    out: dict[str, Any] = {}
    for key, node in raw.items():
        name = f"{prefix}{key}"
        if isinstance(node, dict) and not any(k in node for k in ("low", "high", "choices", "type")):
            out.update(flatten(node, f"{name}."))
        else:
            out[name] = node
    return out


def space_of(raw: dict[str, Any], plain: dict) -> list[Param]:
    """The search space of ``tune.params`` over the plain job config ``plain`` (without its tune node),
    each corner validated (dpexp.config.validation.validate): a value the config refuses is refused here,
    not in a trial."""
    from dpexp.config.validation import ConfigError, validate

    space = [_param(key, spec, plain) for key, spec in flatten(raw).items()]
    for p in space:
        for value in p.corners():
            v = int(value) if p.kind == "int" else value
            try:
                validate(apply(plain, {p.key: v}))
            except ConfigError as err:
                raise TuneInputError(f"tune.params.{p.key}: {v!r} is refused by the config ({err})") from None
    return space

