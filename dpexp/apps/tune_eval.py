"""Evaluating a batch of trials: every (trial, seed) an ordinary run directory
``<tune.out>/trials/<number>/seed_<s>/`` (run.h5, metrics.json), all of the batch's runs through the batched
grid path on all cores (dpexp.apps.batch.run_many), and each trial told as soon as its last run is written.

A trial records ``run_dirs`` (relative to tune.out), ``statuses``, its mean ``metrics`` and, when it is not
complete, ``reason`` as user attributes. A run that fails or a config the trial's values make invalid
fails the trial; a diverged run prunes it; nothing here raises for a bad trial.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from optuna.trial import TrialState

from dpexp.apps.tune_objective import Constraint, Objective, Outcome, evaluate
from dpexp.apps.tune_space import Param, apply

STATES = {"complete": TrialState.COMPLETE, "pruned": TrialState.PRUNED, "fail": TrialState.FAIL}


@dataclass(frozen=True)
class Setup:
    """What every trial of a study shares: the plain job config without its tune node, the command
    line's overrides (tune.* left out), the search space, objectives, constraints, seeds and out."""

    base: dict
    overrides: list[str]
    space: list[Param]
    objectives: list[Objective]
    constraints: list[Constraint]
    seeds: int
    out: Path


def _text(value) -> str:
    return repr(value) if isinstance(value, float) else str(value)


def trial_points(setup: Setup, trial) -> list[tuple[dict, Path, list[str], str | None]]:
    """The (config, run_dir, overrides, None) of each seed of ``trial``: its overrides are the command
    line's with the trial's values and seed in place of any the command line gave for those keys."""
    values = {p.key: trial.params[p.key] for p in setup.space}
    first = setup.base["sim"]["seed"]
    kept = [o for o in setup.overrides if o.split("=", 1)[0].lstrip("+~") not in {*values, "sim.seed"}]
    points = []
    for k in range(setup.seeds):
        seed = first + k
        cfg = apply(setup.base, {**values, "sim.seed": seed})
        extra = [f"{key}={_text(v)}" for key, v in values.items()] + [f"sim.seed={seed}"]
        points.append((cfg, setup.out / "trials" / str(trial.number) / f"seed_{seed}",
                       [*kept, *extra], None))
    return points


def tell(study, setup: Setup, trial, runs: list[tuple[Path, str, dict]], error: str = "") -> Outcome:
    """Record the trial's runs and tell its outcome (``error``: why its runs could not start)."""
    outcome = Outcome("fail", [], [], {}, error) if error else \
        evaluate(setup.objectives, setup.constraints, [(s, m) for _, s, m in runs])
    trial.set_user_attr("run_dirs", [str(d.relative_to(setup.out)) for d, _, _ in runs])
    trial.set_user_attr("statuses", [s for _, s, _ in runs])
    trial.set_user_attr("metrics", outcome.means)
    if outcome.reason:
        trial.set_user_attr("reason", outcome.reason)
    for c, v in zip(setup.constraints, outcome.violations, strict=False):
        trial.set_constraint(c.label, v)
    study.tell(trial, outcome.values or None, state=STATES[outcome.state])
    return outcome


def _valid(points: list) -> str:
    """"" if every point's config validates, else the first error (one line)."""
    from dpexp.config.validation import ConfigError, validate

    try:
        for cfg, *_ in points:
            validate(cfg)
    except ConfigError as err:
        return f"config refused: {err}"
    return ""


def run_batch(study, setup: Setup, trials: list,
              workers: int | None = None) -> Iterator[tuple[object, Outcome]]:
    """Run every seed of every trial of the batch and tell each trial when its runs are written; yields
    (trial, outcome) in the order they finish."""
    from dpexp.apps.batch import run_many
    from dpexp.apps.reuse import reusable

    index: list[tuple[int, int]] = []  # run_many's point index -> (trial in batch, seed k)
    batch: list = []
    runs: dict[int, list] = {}
    for i, trial in enumerate(trials):
        points = trial_points(setup, trial)
        error = _valid(points)
        if error:
            yield trial, tell(study, setup, trial, [], error)
            continue
        runs[i] = [None] * len(points)
        index += [(i, k) for k in range(len(points))]
        batch += points
    for done in run_many(batch, workers, reuse=reusable):
        i, k = index[done.index]
        runs[i][k] = (batch[done.index][1], done.status, done.metrics)
        if all(r is not None for r in runs[i]):
            yield trials[i], tell(study, setup, trials[i], runs.pop(i))
