"""A study's figures, PNG and PDF in the report's journal style (dpexp.apps.report.style.write_png_pdf),
from the study alone:
``history`` (each objective against the trial number, with the best so far for one objective), ``pareto``
(the first two objectives, the Pareto set marked; several objectives only) and ``importance`` (Optuna's
parameter importances, PED-ANOVA, per objective; with at least two complete trials)."""

from __future__ import annotations

import math
from pathlib import Path

from optuna.trial import TrialState

from dpexp.apps.report.style import figsize, write_png_pdf
from dpexp.apps.tune_eval import Setup


def _complete(study) -> list:
    return [t for t in study.get_trials(deepcopy=False) if t.state == TrialState.COMPLETE]


def _feasible(t) -> bool:
    return all(v <= 0 for v in t.constraints.values())


def _history(study, setup: Setup):
    import matplotlib.pyplot as plt

    done = _complete(study)
    n = len(setup.objectives)
    fig, axes = plt.subplots(n, 1, figsize=figsize(2, 2.2 * n), squeeze=False)
    for i, (o, ax) in enumerate(zip(setup.objectives, axes[:, 0], strict=True)):
        ok = [t for t in done if _feasible(t)]
        bad = [t for t in done if not _feasible(t)]
        ax.plot([t.number for t in ok], [t.values[i] for t in ok], "o", ms=4, label="trial")
        if bad:
            ax.plot([t.number for t in bad], [t.values[i] for t in bad], "x", color="0.6", label="infeasible")
        if len(setup.objectives) == 1 and ok:
            pick = min if o.direction == "minimize" else max
            best, xs, ys = None, [], []
            for t in ok:
                best = t.values[0] if best is None else pick(best, t.values[0])
                xs.append(t.number)
                ys.append(best)
            ax.step(xs, ys, where="post", color="C3", label="best so far")
        ax.set_ylabel(o.label)
        ax.legend(fontsize=8)
    axes[-1, 0].set_xlabel("trial")
    axes[0, 0].set_title(f"study {study.study_name}: optimisation history")
    fig.tight_layout()
    return fig


def _pareto(study, setup: Setup):
    import matplotlib.pyplot as plt

    done = _complete(study)
    front = {t.number for t in study.best_trials}
    fig, ax = plt.subplots(figsize=figsize(1, 3.0))
    for group, style, label in (([t for t in done if t.number not in front and _feasible(t)], "o", "trial"),
                                ([t for t in done if not _feasible(t)], "x", "infeasible"),
                                ([t for t in done if t.number in front], "*", "Pareto set")):
        if group:
            ax.plot([t.values[0] for t in group], [t.values[1] for t in group], style, label=label,
                    ms=9 if style == "*" else 4, color="C3" if style == "*" else None)
    ax.set_xlabel(setup.objectives[0].label)
    ax.set_ylabel(setup.objectives[1].label)
    ax.set_title(f"study {study.study_name}: Pareto front")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def importances(study, setup: Setup) -> list[dict[str, float]]:
    """Optuna's parameter importances per objective ({} when there are too few complete trials)."""
    import warnings

    import optuna

    if len(_complete(study)) < 2:
        return [{} for _ in setup.objectives]
    signs = [1.0 if o.direction == "minimize" else -1.0 for o in setup.objectives]  # PED-ANOVA: low is good
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return [optuna.importance.get_param_importances(study, target=lambda t, i=i: signs[i] * t.values[i])
                for i in range(len(setup.objectives))]


def _importance(study, setup: Setup, found: list[dict[str, float]]):
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(found), figsize=figsize(1 if len(found) == 1 else 2, 2.6), squeeze=False)
    for o, imp, ax in zip(setup.objectives, found, axes[0], strict=True):
        keys = list(imp)[::-1]
        ax.barh(keys, [imp[k] for k in keys])
        ax.set_xlabel("importance (PED-ANOVA)")
        ax.set_title(o.label, fontsize=9)
    fig.suptitle(f"study {study.study_name}: parameter importances", fontsize=10)
    fig.tight_layout()
    return fig


def write_figures(study, setup: Setup) -> list[Path]:
    """history, pareto (several objectives) and importance, where there is something to draw."""
    if not _complete(study):
        return []
    files = write_png_pdf(setup.out, "history", lambda: _history(study, setup), [], __file__)
    if len(setup.objectives) > 1 and study.best_trials:
        files += write_png_pdf(setup.out, "pareto", lambda: _pareto(study, setup), [], __file__)
    found = importances(study, setup)
    if all(found) and not any(math.isnan(v) for imp in found for v in imp.values()):
        files += write_png_pdf(setup.out, "importance", lambda: _importance(study, setup, found), [],
                               __file__)
    return files
