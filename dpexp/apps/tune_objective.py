"""Objectives and constraints of a study, from a trial's run metrics; and the float a Hydra job returns
with ``dpexp run objective=METRIC``.

A metric is a name of dpexp.core.metrics.UNITS or a sum of them (``mean_abs_north+mean_abs_east``). An
objective minimises or maximises it, or with ``target: T`` minimises |metric - T|. A constraint
``{metric, max: M}`` (or ``min``) makes a trial infeasible when violated; a metric that is NaN (a run that
never settles) violates it by :data:`NEVER`. A trial's metrics are the means over its seeds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from dpexp.apps.tune_space import TuneInputError
from dpexp.core.metrics import UNITS

DIRECTIONS = ("minimize", "maximize")
NEVER = 1e9  # the violation of a constraint whose metric is NaN (Optuna takes no NaN constraint)


def terms_of(text: Any, field: str) -> tuple[str, ...]:
    """The metric names of ``a`` or ``a+b+...``; TuneInputError for a name that is not a metric."""
    if not isinstance(text, str) or not text.strip():
        raise TuneInputError(f"{field}: {text!r} is not allowed; allowed: a metric name or a sum a+b")
    terms = tuple(t.strip() for t in text.split("+"))
    for t in terms:
        if t not in UNITS:
            raise TuneInputError(f"{field}: '{t}' is not a metric; allowed: {', '.join(UNITS)}, or a sum "
                                 "of them (a+b)")
    return terms


def metric_value(metrics: dict, terms: tuple[str, ...]) -> float:
    """The sum of the named metrics; NaN if one is missing or not a number."""
    total = 0.0
    for t in terms:
        v = metrics.get(t)
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            return math.nan
        total += float(v)
    return total


@dataclass(frozen=True)
class Objective:
    """One objective: a metric (sum), its direction, and an optional target."""

    terms: tuple[str, ...]
    direction: str = "minimize"
    target: float | None = None

    @property
    def label(self) -> str:
        name = "+".join(self.terms)
        return name if self.target is None else f"|{name}-{self.target:g}|"

    def value(self, metrics: dict) -> float:
        v = metric_value(metrics, self.terms)
        return v if self.target is None else abs(v - self.target)


@dataclass(frozen=True)
class Constraint:
    """A bound on a metric (sum): feasible when its violation is <= 0."""

    terms: tuple[str, ...]
    high: float | None = None
    low: float | None = None

    @property
    def label(self) -> str:
        name = "+".join(self.terms)
        return f"{name}<={self.high:g}" if self.high is not None else f"{name}>={self.low:g}"

    def violation(self, metrics: dict) -> float:
        v = metric_value(metrics, self.terms)
        if math.isnan(v):
            return NEVER
        return v - self.high if self.high is not None else self.low - v


def _entry(raw: Any, field: str, keys: tuple[str, ...]) -> dict:
    if not isinstance(raw, dict):
        raise TuneInputError(f"{field}: {raw!r} is not allowed; allowed: a mapping with keys "
                             f"{', '.join(keys)}")
    for k in raw:
        if k not in keys:
            raise TuneInputError(f"{field}.{k}: unknown key; allowed: {', '.join(keys)}")
    return raw


def _bound(value: Any, field: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise TuneInputError(f"{field}: {value!r} is not allowed; allowed: a finite number")
    return float(value)


def objectives_of(raw: Any) -> list[Objective]:
    """``tune.objectives`` checked: one or more {metric, direction, target}."""
    if not isinstance(raw, list) or not raw:
        raise TuneInputError("tune.objectives: empty; allowed: a list of one or more {metric, direction}")
    out = []
    for i, entry in enumerate(raw):
        field = f"tune.objectives[{i}]"
        e = _entry(entry, field, ("metric", "direction", "target"))
        direction = e.get("direction", "minimize")
        if direction not in DIRECTIONS:
            raise TuneInputError(f"{field}.direction: {direction!r} is not allowed; allowed: "
                                 f"{', '.join(DIRECTIONS)}")
        target = e.get("target")
        if target is not None:
            target = _bound(target, f"{field}.target")
            if direction != "minimize":
                raise TuneInputError(f"{field}.direction: {direction} with a target; allowed: minimize "
                                     "(|metric - target| is minimised)")
        out.append(Objective(terms_of(e.get("metric"), f"{field}.metric"), direction, target))
    if len({o.label for o in out}) < len(out):
        raise TuneInputError("tune.objectives: an objective is repeated; allowed: distinct objectives")
    return out


def constraints_of(raw: Any) -> list[Constraint]:
    """``tune.constraints`` checked: each {metric, max} or {metric, min}."""
    if not isinstance(raw, list):
        raise TuneInputError(f"tune.constraints: {raw!r} is not allowed; allowed: a list of {{metric, max}} "
                             "or {metric, min}")
    out = []
    for i, entry in enumerate(raw):
        field = f"tune.constraints[{i}]"
        e = _entry(entry, field, ("metric", "max", "min"))
        if ("max" in e) == ("min" in e):
            raise TuneInputError(f"{field}: needs exactly one bound; allowed: max or min")
        terms = terms_of(e.get("metric"), f"{field}.metric")
        if "max" in e:
            out.append(Constraint(terms, high=_bound(e["max"], f"{field}.max")))
        else:
            out.append(Constraint(terms, low=_bound(e["min"], f"{field}.min")))
    return out


@dataclass(frozen=True)
class Outcome:
    """What a trial's runs give: its state (complete, pruned, fail), objective values and constraint
    violations (complete only), the mean metrics, and why it is not complete ("" if it is)."""

    state: str
    values: list[float]
    violations: list[float]
    means: dict[str, float]
    reason: str = ""


def _means(results: list[tuple[str, dict]], names: set[str]) -> dict[str, float]:
    return {n: sum(metric_value(m, (n,)) for _, m in results) / len(results) for n in sorted(names)}


def evaluate(objectives: list[Objective], constraints: list[Constraint],
             results: list[tuple[str, dict]]) -> Outcome:
    """The outcome of a trial from its runs' (status, metrics): a failed run fails the trial, a diverged
    one prunes it, and so does an objective that is not a finite number (a mean over seeds of a
    settling time that one seed never reaches, say)."""
    names = {t for o in [*objectives, *constraints] for t in o.terms}
    bad = [s for s, _ in results if s != "ok"]
    if "failed" in bad:
        return Outcome("fail", [], [], {}, f"{bad.count('failed')} of {len(results)} runs failed")
    if bad:
        return Outcome("pruned", [], [], {}, f"{len(bad)} of {len(results)} runs {bad[0]}")
    means = _means(results, names)
    values = [o.value(means) for o in objectives]
    for o, v in zip(objectives, values, strict=True):
        if not math.isfinite(v):
            return Outcome("pruned", [], [], means, f"{o.label} is not a number (never settles?)")
    return Outcome("complete", values, [c.violation(means) for c in constraints], means)
