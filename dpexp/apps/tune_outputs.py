"""A study's tables and ready configs, each written atomically into ``tune.out``:

* ``trials.csv``: one row per trial: number, state, the parameters, the objectives (by label), the mean
  metrics they use, feasibility, why it is not complete, its run directories and its retry;
* ``best.yaml`` (one objective): the best feasible trial as an experiment file, ``# @package _global_``
  with the study's group choices and every value that differs from them (the tuned keys and the
  command line's values), so ``cp best.yaml conf/experiment/tuned.yaml; dpexp run experiment=tuned``
  runs it again;
* ``pareto.csv`` and ``pareto/trial_<n>.yaml`` (several objectives): the Pareto set, the same way.
"""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd
import yaml
from optuna.trial import TrialState

from dpexp.apps.tune_eval import Setup
from dpexp.apps.tune_space import apply
from dpexp.io.atomic import atomic_write

GROUPS = ("ship", "sea", "sensors", "controller", "actuators", "observer", "sim")  # choices in best.yaml


def trials_frame(study, setup: Setup) -> pd.DataFrame:
    """The study's trials as a table (module docstring)."""
    rows = []
    for t in study.get_trials(deepcopy=False):
        row = {"number": t.number, "state": t.state.name}
        row.update({f"params_{p.key}": t.params.get(p.key) for p in setup.space})
        for i, o in enumerate(setup.objectives):
            row[o.label] = t.values[i] if t.values else math.nan
        row.update({f"metric_{k}": v for k, v in t.user_attrs.get("metrics", {}).items()})
        row["feasible"] = all(v <= 0 for v in t.constraints.values()) if t.state == TrialState.COMPLETE \
            else False
        row["reason"] = t.user_attrs.get("reason", "interrupted" if t.user_attrs.get("interrupted") else "")
        row["run_dirs"] = ";".join(t.user_attrs.get("run_dirs", []))
        row["retry_of"] = t.user_attrs.get("retry_of", "")
        row["duration_s"] = t.duration.total_seconds() if t.duration else math.nan
        rows.append(row)
    return pd.DataFrame(rows)


def _nested(values: dict[str, object]) -> dict:
    out: dict = {}
    for key, value in values.items():
        *parents, leaf = key.split(".")
        node = out
        for part in parents:
            node = node.setdefault(part, {})
        node[leaf] = value
    return out


def _differences(cfg: dict, ref: dict, prefix: str = "") -> dict[str, object]:
    """Dotted keys whose value in ``cfg`` is not the one in ``ref``."""
    out: dict[str, object] = {}
    for key, value in cfg.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict) and isinstance(ref.get(key), dict):
            out.update(_differences(value, ref[key], f"{name}."))
        elif key not in ref or ref[key] != value:
            out[name] = value
    return out


def experiment_yaml(setup: Setup, choices: dict[str, str], reference: dict, trial, header: str) -> str:
    """The experiment file of a trial (module docstring); ``reference`` is the plain config of the group
    choices alone, ``header`` the comment lines on top."""
    values = {p.key: trial.params[p.key] for p in setup.space}
    cfg = apply(setup.base, values)
    cfg.pop("tune", None)
    diff = _differences(cfg, reference)
    body = {"defaults": [{f"override /{g}": choices[g]} for g in GROUPS if choices.get(g)],
            **_nested(diff)}
    text = yaml.safe_dump(body, sort_keys=False, width=100)
    return f"# @package _global_\n{header}{text}"


def _header(study_name: str, trial, setup: Setup, what: str) -> str:
    lines = [f"dpexp tune: study {study_name}, trial {trial.number} ({what})"]
    lines += [f"  {o.label} = {v:.6g}" for o, v in zip(setup.objectives, trial.values, strict=True)]
    lines += [f"  {p.key} = {trial.params[p.key]!r}" for p in setup.space]
    lines.append("run it: cp THIS.yaml conf/experiment/tuned.yaml && dpexp run experiment=tuned")
    return "".join(f"# {ln}\n" for ln in lines)


def _yaml_file(path: Path, text: str) -> Path:
    return atomic_write(path, lambda tmp: Path(tmp).write_text(text))


def write_tables(study, setup: Setup, choices: dict[str, str], reference: dict) -> list[Path]:
    """trials.csv, and best.yaml or pareto.csv with pareto/trial_<n>.yaml; returns the files."""
    frame = trials_frame(study, setup)
    files = [atomic_write(setup.out / "trials.csv", lambda tmp: frame.to_csv(tmp, index=False))]
    if len(setup.objectives) == 1:
        try:
            best = study.best_trial
        except ValueError:  # no complete, feasible trial yet
            return files
        text = experiment_yaml(setup, choices, reference, best,
                               _header(study.study_name, best, setup, f"best of {len(frame)}"))
        return [*files, _yaml_file(setup.out / "best.yaml", text)]
    front = sorted(study.best_trials, key=lambda t: t.number)
    table = frame[frame["number"].isin([t.number for t in front])]
    files.append(atomic_write(setup.out / "pareto.csv", lambda tmp: table.to_csv(tmp, index=False)))
    for t in front:
        what = f"Pareto point, {len(front)} of {len(frame)}"
        text = experiment_yaml(setup, choices, reference, t, _header(study.study_name, t, setup, what))
        files.append(_yaml_file(setup.out / "pareto" / f"trial_{t.number}.yaml", text))
    return files
