"""The dynamic DP capability: per law and direction, the largest level of the scale at which time-domain
runs of the whole loop (sensors, observer, law, thrusters, slowly varying wave drift) hold position in
every seed (dpexp.apps.capability_points: the environment of a level and the criteria).

**The search.** The static limit L_s of the direction (dpexp.physics.capability.static) is the upper
bound: it is tried first, and a direction that holds there gets L_s (``dynamic_at_static``: the dynamic
capability is then at least the static one, reported as the static one). Otherwise the level is bisected
in [0, L_s] (level 0, no environment, counts as held without a run) until the bracket is narrower than
``capability.tol``; the result is the bracket's lower end, the highest level seen to hold. Like the
static search, the bisection assumes that holding is monotone in the level inside the bracket. So the
dynamic capability never exceeds the static one, by construction; and with ``seeds`` draws per level a
level counts as held only when every draw holds (DNV-ST-0111 Level 3 asks for the time-domain criteria to
hold; the number of draws is the study's choice).

**The runs.** Every bisection round puts the runs of all (law, direction, seed) still searching into
one batch of :func:`dpexp.core.batch.integrate_iter` (threads on every core, the compiled loop
releases the GIL), each problem prepared as the threads need it; no run file is written, only each run's
criteria into the study's results file (dpexp.apps.capability_results), so a rerun resumes. A run that
diverges is a run that did not hold; a point whose config or set-up fails is not held either, said once
on stderr and not stored (it is tried again on a rerun).
"""

from __future__ import annotations

import sys
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
import pandas as pd

from dpexp.apps.capability_points import Outcome, outcome, point_config, transient_of
from dpexp.apps.capability_results import Results, level_key
from dpexp.physics.capability import get_scale


class Law(NamedTuple):
    """One curve of a study: its ``label`` (``law`` column), its results ``key``
    (dpexp.apps.capability_results.study_key), its resolved plain config and its static table."""

    label: str
    key: str
    plain: dict
    static: pd.DataFrame


@dataclass
class Search:
    """The bisection of one (law, direction) (module docstring)."""

    law: Law
    direction: float
    upper: float
    tol: float
    lo: float = 0.0
    hi: float | None = None
    at_static: bool | None = None  # None: the static level not tried yet
    held: list[Outcome] = field(default_factory=list)  # the runs at lo
    failed: list[Outcome] = field(default_factory=list)  # the runs at hi

    def level(self) -> float | None:
        """The level to try next, or None when the search is done."""
        if self.upper <= 0.0 or self.at_static is True:
            return None
        if self.at_static is None:
            return level_key(self.upper)
        return None if self.hi - self.lo <= self.tol else level_key(0.5 * (self.lo + self.hi))

    def record(self, level: float, runs: list[Outcome]) -> None:
        """The runs of every seed at ``level``."""
        held = all(r.held for r in runs)
        if self.at_static is None:
            self.at_static = held
        if held:
            self.lo, self.held = level, runs
        else:
            self.hi, self.failed = level, runs


def searches(laws: Sequence[Law]) -> list[Search]:
    """One search per law and direction of its static table."""
    return [Search(law, float(d), float(s), float(law.plain["capability"]["tol"]))
            for law in laws for d, s in law.static[["direction", "static_level"]].to_numpy()]


class Stats(NamedTuple):
    """What a study did: runs integrated, runs found in the results file, bisection rounds."""

    ran: int
    reused: int
    rounds: int


def _seeds(search: Search) -> int:
    return int(search.law.plain["capability"]["seeds"])


def run_dynamic(todo: list[Search], results: Results, workers: int | None = None, progress: bool = True,
                on_run: Callable[[], None] | None = None) -> Stats:
    """Run every search of ``todo`` to its end (module docstring); ``results`` gives the runs already
    done and takes the new ones (flushed when this returns or is interrupted). ``on_run`` is called
    after each integrated run (a test's hook)."""
    from tqdm import tqdm

    ran = reused = rounds = 0
    bar = tqdm(total=0, desc="dpexp capability", unit="run", delay=2.0, disable=None if progress else True)
    try:
        while True:
            tasks = [(s, lvl, k) for s in todo if (lvl := s.level()) is not None for k in range(_seeds(s))]
            if not tasks:
                return Stats(ran, reused, rounds)
            rounds += 1
            new = [t for t in tasks if results.get(t[0].law.key, t[0].direction, t[1], t[2]) is None]
            reused += len(tasks) - len(new)
            bar.total += len(new)
            bar.set_postfix_str(f"round {rounds}")
            failed = {}
            for task, out in _integrate(new, workers, failed):
                s, lvl, k = task
                if out.status != "failed":
                    results.add(s.law.key, s.law.label, s.direction, lvl, k, out)
                    ran += 1
                    if on_run is not None:
                        on_run()
                bar.update(1)
            for s in {id(t[0]): t[0] for t in tasks}.values():
                lvl = s.level()
                runs = [failed.get((id(s), k)) or results.get(s.law.key, s.direction, lvl, k)
                        for k in range(_seeds(s))]
                s.record(lvl, runs)
    finally:
        bar.close()
        results.flush()


def _integrate(tasks: list[tuple], workers: int | None, failed: dict):
    """(task, Outcome) of every (search, level, seed) task, integrated in parallel threads, in order;
    a task whose config or problem cannot be made is a failed outcome (its error said once), also put
    into ``failed`` under (id(search), seed)."""
    from dpexp.apps.runner import prepare
    from dpexp.config.validation import validate
    from dpexp.core import batch

    queue: deque = deque()
    said: set[str] = set()
    done: deque = deque()

    def problems():
        for task in tasks:
            s, lvl, k = task
            try:
                eff, prob = prepare(validate(point_config(s.law.plain, s.direction, lvl, k)))
            except Exception as err:  # noqa: BLE001 - a point that cannot be made is not held
                line = f"dpexp capability: {s.law.label}, {s.direction:g} deg, level {lvl:g}: {err}"
                if str(err) not in said:
                    said.add(str(err))
                    print(line, file=sys.stderr)
                failed[(id(s), k)] = Outcome(False, "failed", np.inf, np.inf)
                done.append((task, failed[(id(s), k)]))
                continue
            queue.append((task, np.deg2rad(eff.sim.eta_d[2]), eff.sim.eta_d))
            yield prob

    for traj in batch.integrate_iter(problems(), workers):
        while done:
            yield done.popleft()
        task, psi_d, eta_d = queue.popleft()
        cap = task[0].law.plain["capability"]
        target = np.array([eta_d[0], eta_d[1], psi_d])
        yield task, outcome(traj.signals["time"], traj.signals["eta"], traj.status, target,
                            transient_of(cap), cap["max_excursion"], cap["max_heading"])
    while done:
        yield done.popleft()


def _worst(runs: list[Outcome]) -> tuple[float, float]:
    """The largest excursion and heading error over the runs of one level (NaN without runs)."""
    if not runs:
        return np.nan, np.nan
    return max(r.excursion for r in runs), max(r.heading for r in runs)


def dynamic_row(s: Search) -> dict:
    """The ``dynamic_*`` columns of one direction: the level held, the scale's environment there, the
    worst criteria of its runs, whether the static level held, the lowest level that failed and its
    worst criteria (NaN where there is none)."""
    scale = get_scale(s.law.plain["capability"]["levels"])
    env = scale.at(s.lo)
    exc, head = _worst(s.held)
    fexc, fhead = _worst(s.failed)
    return {"dynamic_level": s.lo, "dynamic_wind_speed": env.wind_speed,
            "dynamic_beaufort": int(scale.number(env.wind_speed)), "dynamic_hs": env.hs,
            "dynamic_tp": env.tp, "dynamic_current": env.current, "dynamic_excursion": exc,
            "dynamic_heading": head, "dynamic_at_static": bool(s.at_static),
            "dynamic_fail_level": np.nan if s.hi is None else s.hi, "fail_excursion": fexc,
            "fail_heading": fhead}


def capability_table(todo: list[Search]) -> pd.DataFrame:
    """One row per law and direction: ``law``, the static columns (dpexp.physics.capability.COLUMNS)
    and :func:`dynamic_row`'s, in the order of the searches."""
    rows = []
    for s in todo:
        st = s.law.static.set_index("direction").loc[s.direction].to_dict()
        rows.append({"law": s.law.label, "direction": s.direction, **st, **dynamic_row(s)})
    return pd.DataFrame(rows)
