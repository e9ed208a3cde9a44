"""A study's storage, sampler and trial bookkeeping: resume after a kill, count toward ``tune.n_trials``,
and ask trials again that a killed worker left running.

The study lives in an Optuna RDB storage: ``sqlite:///<tune.out>/study.db`` by default, or any RDB URL
(``tune.storage``; PostgreSQL or MySQL for workers on several machines). Every asked trial records its
worker (machine token and pid, dpexp.io.atomic.machine_token); the workers of one ``tune.out`` ask and
claim under its lock file (``.tune.lock``). A RUNNING trial is lost when its worker ran on this machine
and is gone; when it has no worker (killed between ask and claim) and the storage is the default SQLite
file (whose workers share the lock) or it is older than :data:`UNCLAIMED`; or when it ran elsewhere and is
older than ``tune.stale_after``. A lost trial is marked FAIL with the user attribute ``interrupted`` and
its parameters are enqueued once more (``retry_of``: the lost trial's number).
Trials counted toward ``n_trials``: COMPLETE, PRUNED and FAIL, less the interrupted ones.
"""

from __future__ import annotations

import hashlib
import json
import os
from datetime import datetime
from pathlib import Path

import numpy as np
import optuna
from optuna.trial import TrialState

from dpexp.apps.tune_eval import Setup
from dpexp.apps.tune_space import Param, TuneInputError, apply
from dpexp.io.atomic import machine_token

UNCLAIMED = 60.0  # s: a running trial without a worker (killed between ask and claim) is lost after this
FINISHED = (TrialState.COMPLETE, TrialState.PRUNED, TrialState.FAIL)


def worker() -> str:
    """This process as a worker: its machine token and pid."""
    return f"{machine_token()}-{os.getpid()}"


def storage_url(storage: str | None, out: Path) -> str:
    """``tune.storage``, or the SQLite file under ``tune.out``."""
    return storage or f"sqlite:///{(out / 'study.db').resolve()}"


def storage(url: str) -> optuna.storages.RDBStorage:
    """The RDB storage; TuneInputError for a URL SQLAlchemy cannot use (a malformed URL, an unknown
    dialect, a driver not installed). A server that does not answer is a fault (exit code 1)."""
    from sqlalchemy.exc import ArgumentError

    kwargs = {"connect_args": {"timeout": 60}} if url.startswith("sqlite") else {"pool_pre_ping": True}
    try:
        return optuna.storages.RDBStorage(url, engine_kwargs=kwargs)
    except (ArgumentError, ImportError) as err:
        raise TuneInputError(f"tune.storage: {url!r} cannot be used ({type(err).__name__}: "
                             f"{str(err).splitlines()[0]}); allowed: null (SQLite under tune.out) or an RDB "
                             "URL such as postgresql://user:pw@host/db with its driver installed") from None


IGNORED = ("paths", "store")  # config parts that do not change what a trial computes


def definition(setup: Setup) -> dict[str, str]:
    """The study's definition as stored with it (a rerun must give the same): the runs' config (its
    sha256, without IGNORED and the tuned keys' values), the seeds, the space, objectives, constraints."""
    kept = {k: v for k, v in setup.base.items() if k not in IGNORED}
    base = apply(kept, {p.key: None for p in setup.space if p.key.split(".")[0] not in IGNORED})
    config = json.dumps(base, sort_keys=True, default=str).encode()
    return {"params": json.dumps([[p.key, p.kind, p.low, p.high, p.log, p.step, list(p.choices)]
                                  for p in setup.space]),
            "objectives": json.dumps([o.label for o in setup.objectives]),
            "constraints": json.dumps([c.label for c in setup.constraints]), "seeds": str(setup.seeds),
            "config": hashlib.sha256(config).hexdigest()[:16]}


def open_study(name: str, url: str, setup: Setup) -> optuna.Study:
    """Create the study in the storage at ``url`` or load it to resume; TuneInputError naming what
    differs if the stored one was defined otherwise (:func:`definition`)."""
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(study_name=name, storage=storage(url), load_if_exists=True,
                                directions=[o.direction for o in setup.objectives])
    mine, stored = definition(setup), study.user_attrs.get("dpexp_definition")
    if stored is None:
        study.set_user_attr("dpexp_definition", mine)
        return study
    differs = [k for k in mine if stored.get(k) != mine[k]]
    if differs:
        what = "config for its runs (groups and keys other than tune.*)" if differs[0] == "config" else \
            f"tune.{differs[0]} ({stored.get(differs[0])})"
        raise TuneInputError(f"tune.study: '{name}' in {url} was made with another {what}; allowed: the "
                             "same, or another tune.study (or tune.out)")
    return study


def sampler(kind: str, n_objectives: int, seed: int, n_trials: int) -> optuna.samplers.BaseSampler:
    """The sampler for the next batch, seeded by (``tune.seed``, trials so far): reproducible, and a resumed
    study does not draw its first trials again."""
    state = int(np.random.SeedSequence([seed, n_trials]).generate_state(1)[0])
    if kind == "auto":
        kind = "tpe" if n_objectives == 1 else "nsga2"
    if kind == "nsga2":
        return optuna.samplers.NSGAIISampler(seed=state, population_size=max(8, min(50, 4 * n_objectives)))
    if kind == "random":
        return optuna.samplers.RandomSampler(seed=state)
    return optuna.samplers.TPESampler(seed=state, constant_liar=True, multivariate=True)


def counted(trials: list) -> int:
    """Trials that count toward ``tune.n_trials``."""
    return sum(t.state in FINISHED and not t.user_attrs.get("interrupted") for t in trials)


def _lost(t, now: datetime, stale_after: float, local: bool) -> bool:
    owner = t.user_attrs.get("worker")
    age = (now - t.datetime_start).total_seconds() if t.datetime_start else 0.0
    if owner is None:
        return local or age > UNCLAIMED
    token, _, pid = owner.rpartition("-")
    if token != machine_token():
        return age > stale_after
    if int(pid) == os.getpid():
        return False
    try:
        os.kill(int(pid), 0)
    except ProcessLookupError:
        return True
    except PermissionError:
        return False
    return False


def release(study: optuna.Study, trial_ids: list[int]) -> None:
    """Mark running trials FAIL as interrupted (a trial another worker finished meanwhile is skipped)."""
    for trial_id in trial_ids:
        try:
            optuna.trial.Trial(study, trial_id).set_user_attr("interrupted", True)
            study.tell(study._storage.get_trial_number_from_id(trial_id), state=TrialState.FAIL)
        except (RuntimeError, ValueError, optuna.exceptions.UpdateFinishedTrialError):
            continue


def recover(study: optuna.Study, stale_after: float, local: bool) -> int:
    """Release every lost running trial, then enqueue once the parameters of each interrupted trial that
    has no retry yet; returns how many were enqueued. ``local``: the storage is the default SQLite file
    and the caller holds the lock of its ``tune.out`` (module docstring)."""
    now = datetime.now()
    trials = study.get_trials(deepcopy=False)
    release(study, [t._trial_id for t in trials if t.state == TrialState.RUNNING and
                    _lost(t, now, stale_after, local)])
    trials = study.get_trials(deepcopy=False)
    retried = {t.user_attrs.get("retry_of") for t in trials}
    orphans = [t for t in trials if t.state == TrialState.FAIL and t.user_attrs.get("interrupted")
               and t.number not in retried]
    for t in orphans:
        study.enqueue_trial(t.params, user_attrs={"retry_of": t.number})
    return len(orphans)


def ask(study: optuna.Study, space: list[Param]) -> optuna.Trial:
    """A new trial (an enqueued one first), claimed by this worker."""
    trial = study.ask({p.key: p.distribution() for p in space})
    trial.set_user_attr("worker", worker())
    return trial


def running(trials: list) -> int:
    """Trials asked and not finished (this or another worker's)."""
    return sum(t.state == TrialState.RUNNING for t in trials)
