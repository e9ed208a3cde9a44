"""``dpexp tune [overrides]``: an Optuna study over config keys, its trials run as ordinary dpexp runs.

The overrides are those of ``dpexp run`` (groups and keys), with the ``tune`` group (``tune=default``,
the README's worked study, unless another option is given; keys in dpexp/conf/tune/default.yaml). The
config, the search space (dpexp.apps.tune_space), the objectives and constraints
(dpexp.apps.tune_objective) and every corner of the space are checked before anything is written: bad
input is one line, exit code 2, no file. Then trials are asked ``tune.batch`` at a time (ask-and-tell,
dpexp.apps.tune_study), run side by side (dpexp.apps.tune_eval) and told one by one, until the study in
its storage has ``tune.n_trials`` counted trials; a rerun resumes it, a rerun with more adds trials. The
tables and configs (dpexp.apps.tune_outputs) are written after every batch, the figures
(dpexp.apps.tune_plots) at the end.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from dpexp.apps.tune_eval import Setup
from dpexp.apps.tune_space import TuneInputError

USAGE = ("usage: dpexp tune [tune=NAME] [tune.n_trials=N] [tune.storage=URL] [overrides]   (tune.* keys: "
         "dpexp/conf/tune/default.yaml; README 'Tuning')\n")


def _group_choice(overrides: list[str]) -> list[str]:
    if any(o.split("=")[0].lstrip("+") == "tune" for o in overrides):
        return overrides
    return ["tune=default", *overrides]


def _reference(choices: dict[str, str]) -> dict:
    """The plain config of the study's group choices alone (what best.yaml's values differ from)."""
    from omegaconf import OmegaConf

    from dpexp.apps.api import compose
    from dpexp.apps.tune_outputs import GROUPS

    cfg = compose([f"{g}={choices[g]}" for g in GROUPS if choices.get(g)])
    return OmegaConf.to_container(cfg, resolve=True)


def setup_of(overrides: list[str]) -> tuple[Setup, object, dict[str, str]]:
    """The study's shared setup, its typed tune config and its group choices, all checked
    (TuneInputError, one line, on the first bad one)."""
    from dpexp.apps.jobconfig import job_config
    from dpexp.apps.precheck import PrecheckError, _parser, check_overrides
    from dpexp.apps.tune_objective import constraints_of, objectives_of
    from dpexp.apps.tune_space import space_of
    from dpexp.config.validation import validate

    overrides = _group_choice(overrides)
    try:
        check_overrides(overrides, False)
    except (PrecheckError, ValueError) as err:
        raise TuneInputError(str(err).replace("dpexp run -m", "dpexp tune")) from None
    plain, full = job_config(overrides, {}, _parser())
    tune = validate(plain).tune
    if plain.get("grid") is not None:
        raise TuneInputError("grid: a grid inside a study is not allowed; allowed: grid=null (the study "
                             "batches its trials itself)")
    base = {**plain, "tune": None, "objective": None}
    objectives = objectives_of(plain["tune"]["objectives"])
    constraints = constraints_of(plain["tune"]["constraints"])
    space = space_of(plain["tune"]["params"], base)
    kept = [o for o in overrides if o.split("=")[0].lstrip("+~").split(".")[0] != "tune"]
    choices = {k: str(v) for k, v in full.hydra.runtime.choices.items() if v is not None}
    return Setup(base, kept, space, objectives, constraints, tune.seeds, Path(tune.out)), tune, choices


def _out_dir(out: Path) -> None:
    from dpexp.io.faults import OutputError, probe_writable

    try:
        probe_writable(out)
    except OSError as err:
        raise OutputError(f"tune.out: cannot write {out}: {err.strerror or err}; choose a writable "
                          "directory") from None


def _progress(study, setup: Setup, n_trials: int) -> str:
    from dpexp.apps.tune_study import counted

    line = f"dpexp tune: {counted(study.get_trials(deepcopy=False))}/{n_trials} trials"
    if len(setup.objectives) == 1:
        try:
            best = study.best_trial
            line += f"; best {setup.objectives[0].label} = {best.values[0]:.4g} (trial {best.number})"
        except ValueError:
            line += "; no complete feasible trial yet"
    return line


def optimise(study, setup: Setup, tune, write, workers: int | None = None) -> int:
    """Ask, run and tell batches until the study has ``tune.n_trials`` counted trials (this and other
    workers'); ``write()`` after every batch. Returns the trials this process ran. On an interrupt the
    batch's unfinished trials are released (failed as interrupted, asked again by the next run)."""
    from dpexp.apps import tune_study as ts
    from dpexp.apps.tune_eval import run_batch
    from dpexp.io.atomic import locked

    ran = 0
    while True:
        with locked(setup.out / ".tune.lock"):  # the workers of this out ask and claim one at a time
            ts.recover(study, tune.stale_after, tune.storage is None)
            trials = study.get_trials(deepcopy=False)
            todo = min(tune.batch, tune.n_trials - ts.counted(trials) - ts.running(trials))
            if todo <= 0:
                return ran
            study.sampler = ts.sampler(tune.sampler, len(setup.objectives), tune.seed, len(trials))
            batch = [ts.ask(study, setup.space) for _ in range(todo)]
        told: set[int] = set()
        try:
            for trial, _ in run_batch(study, setup, batch, workers):
                told.add(trial.number)
        finally:
            ts.release(study, [t._trial_id for t in batch if t.number not in told])
        ran += len(told)
        write()
        print(_progress(study, setup, tune.n_trials), file=sys.stderr)


def study(overrides: list[str], workers: int | None = None) -> tuple[object, Setup, list[Path], int]:
    """Run a whole study (module docstring): (the Optuna study, its setup, the files written, the trials
    this process ran)."""
    from dpexp.apps import tune_study as ts
    from dpexp.apps.tune_outputs import write_tables
    from dpexp.apps.tune_plots import write_figures
    from dpexp.io.faults import mark_started

    setup, tune, choices = setup_of(overrides)
    _out_dir(setup.out)
    url = ts.storage_url(tune.storage, setup.out)
    reference = _reference(choices)
    if tune.storage is not None:
        ts.storage(url)  # a URL that cannot be used is bad input: refused before any file is written
    mark_started()
    setup.out.mkdir(parents=True, exist_ok=True)
    opt = ts.open_study(tune.study, url, setup)
    ran = optimise(opt, setup, tune, lambda: write_tables(opt, setup, choices, reference), workers)
    files = write_tables(opt, setup, choices, reference) + write_figures(opt, setup)
    return opt, setup, files, ran


def main(args: list[str]) -> int:
    """The command (module docstring); TuneInputError for bad input (dpexp.cli: exit code 2)."""
    if any(a in ("-h", "--help") for a in args):
        print(USAGE, end="")
        return 0
    flags = [a for a in args if a.startswith("-")]
    if flags:
        raise TuneInputError(f"'{flags[0]}': unknown option; allowed: --help (a study is not a multirun)")
    start = time.perf_counter()
    opt, setup, files, ran = study(args)
    from dpexp.apps.tune_study import counted

    print(f"{_progress(opt, setup, counted(opt.get_trials(deepcopy=False)))}; ran {ran} here in "
          f"{time.perf_counter() - start:.1f} s; wrote {', '.join(str(f) for f in files)}")
    return 0
