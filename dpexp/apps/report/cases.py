"""The paper's four simulation cases, run into ``runs/report/`` or reused when they already exist.

The four cases are the columns of Table 1 of Hu, Du & Krstic (2019): the proposed law tau (eqs. 10-26)
and the baseline tau_com of Du et al. (eqs. 36-37), each on Example 1 (supply ship, sea state 2) and
Example 2 (semisubmersible, sea state 3), with the paper's parameters (the configs' defaults, Sec. 4.1).

Reuse rule: ``<out>/<case>/run.h5`` (seed 0) or ``<out>/<case>/seed_<k>/run.h5`` (seed k > 0) is reused
when it can be read, its root attribute ``config`` (the resolved YAML) equals the config that would be
run now and the input files it recorded have the same content; otherwise (missing, unreadable, stale)
the case is simulated again and the file replaced (atomically, by :func:`dpexp.io.store.write_run`).
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

DEFAULT_DURATION = 1000.0
"""Horizon of the report runs (s).

The paper does not print its horizon. 1000 s is dpexp's default ``sim.duration``; it covers the paper's
longest finite settling time (507 s, Example 2, Table 1) about twice, and equals the sigma-leakage time
constant 1/(sigma Gamma) of the surge and sway weights, so the baseline's slow weight growth is visible.
"""


@dataclass(frozen=True)
class Case:
    """One simulated case: a column of Table 1 (Hu et al. 2019, Table 1) or of the comparison table."""

    key: str  # run directory name
    law: str  # controller config: proposed | baseline | pid
    experiment: str  # experiment config: example1 | example2
    label: str  # column heading, as in the paper
    feed: tuple[str, ...] = ()  # overrides of what the law is fed (observer, controller.position/velocity)

    @property
    def example(self) -> int:
        return int(self.experiment[-1])


CASES: tuple[Case, ...] = (
    Case("proposed_example1", "proposed", "example1", "tau, Ex. 1"),
    Case("proposed_example2", "proposed", "example2", "tau, Ex. 2"),
    Case("baseline_example1", "baseline", "example1", "tau_com, Ex. 1"),
    Case("baseline_example2", "baseline", "example2", "tau_com, Ex. 2"),
)


def case_by_key(key: str) -> Case:
    """The case whose run directory is ``key``."""
    return next(c for c in CASES if c.key == key)


LAWS = {"proposed": "proposed tau (eqs. 10-26)", "baseline": "baseline tau_com (eqs. 36-37)",
        "pid": "PID (dpexp.control.pid_law)"}


def overrides(case: Case, duration: float, seed: int) -> list[str]:
    """The ``dpexp run`` overrides of one case: the paper's parameters, only horizon, seed and the
    case's feed (nothing for the paper's four cases) set."""
    return [f"experiment={case.experiment}", f"controller={case.law}", *case.feed,
            f"sim.duration={float(duration)}", f"sim.seed={int(seed)}"]


def run_dir(out: Path, case: Case, seed: int) -> Path:
    """Where a case's run lives: ``<out>/<case>`` for seed 0, ``<out>/<case>/seed_<k>`` otherwise."""
    base = Path(out) / case.key
    return base if seed == 0 else base / f"seed_{seed}"


def stored_config(path: Path) -> str | None:
    """The resolved YAML stored in a run file, or None if the file is missing or unreadable."""
    from dpexp.io.store import RunFileError, read_header

    try:
        return read_header(path).config
    except RunFileError:
        return None


@dataclass
class Job:
    """One (case, seed) run: its overrides, resolved config and file."""

    case: Case
    seed: int
    overrides: list[str]
    resolved: str
    path: Path
    config: object = None  # the composed DictConfig (the batched path runs it), None: composed again

    @property
    def reusable(self) -> bool:
        """The run file exists, can be read, was made from this config and from input files with the
        content they have now (dpexp.apps.reuse.inputs_unchanged); an unreadable one is said in one line."""
        from dpexp.apps.reuse import inputs_unchanged
        from dpexp.io.store import RunFileError, read_header, same_experiment

        if not self.path.is_file():
            return False
        try:
            head = read_header(self.path)
        except RunFileError as err:
            print(f"dpexp report: {err}; running it again", file=sys.stderr)
            return False
        return same_experiment(head.config, self.resolved) and inputs_unchanged(head.inputs, self.resolved)


def plan(out: Path, duration: float, seeds: int, cases: tuple[Case, ...] = CASES,
         extra: tuple[str, ...] = ()) -> list[Job]:
    """Every (case, seed) job of ``cases``, composed now (seeds 0 .. seeds-1), with the user's overrides
    ``extra`` where they apply (:func:`dpexp.apps.report.overrides.compose_case`)."""
    from dpexp.apps.report.overrides import compose_case, with_seed
    from dpexp.io.store import config_text

    jobs = []
    for case in cases:
        applied, base = compose_case(tuple(overrides(case, duration, 0)), case.feed, tuple(extra))
        for seed in range(seeds):
            cfg = with_seed(base, seed)
            jobs.append(Job(case, seed, [*overrides(case, duration, seed), *applied], config_text(cfg),
                            run_dir(out, case, seed) / "run.h5", cfg))
    return jobs


def execute(job: Job) -> None:
    """Simulate one job and write its run.h5 and metrics.json (atomic writes)."""
    from dpexp.apps.api import compose, simulate
    from dpexp.core.metrics import UNITS
    from dpexp.io.store import write_metrics, write_run

    result = simulate(compose(job.overrides))
    result.overrides = list(job.overrides)
    write_run(job.path, result)
    units = {k: UNITS.get(k, "") for k in result.metrics}
    write_metrics(job.path.parent / "metrics.json", result.metrics, units, result.status)


def ensure_runs(out: Path, duration: float = DEFAULT_DURATION, seeds: int = 1, progress: bool = True,
                run: Callable[[Job], None] | None = None, cases: tuple[Case, ...] = CASES,
                extra: tuple[str, ...] = ()) -> tuple[list[Job], list[Job]]:
    """Run whatever is missing (or stale) of ``cases``; return (all jobs, jobs that ran).

    Parameters
    ----------
    out : Path
        The report directory (``runs/report``).
    duration : float
        Horizon in seconds (see :data:`DEFAULT_DURATION`).
    seeds : int
        Number of seeds per case (Monte Carlo over ``sim.seed`` = 0 .. seeds-1).
    progress : bool
        Show a tqdm bar over the cases being run.
    run : callable or None
        What runs a job (a test can count calls); None: all of them in parallel threads, the batched
        grid path (:func:`dpexp.apps.report.batched.run_jobs`).
    cases : tuple of Case
        The cases (default: the paper's four, :data:`CASES`; the report adds the comparison's).
    extra : tuple of str
        The user's config overrides (:mod:`dpexp.apps.report.overrides`).
    """
    jobs = plan(Path(out), duration, seeds, cases, extra)
    todo = [j for j in jobs if not j.reusable]
    if todo and run is None:  # in parallel threads (dpexp.apps.batch.run_many)
        from dpexp.apps.report.batched import run_jobs

        run_jobs(todo, progress)
    elif todo:
        for job in todo:
            run(job)
    return jobs, todo


def _fmt(value) -> str:
    """A config value in one short line (lists and matrices inline)."""
    from omegaconf import OmegaConf

    if OmegaConf.is_config(value):
        value = OmegaConf.to_container(value)
    return str(value).replace("'", "")


def modelling_choices(config_yaml: str) -> list[str]:
    """The modelling choices of one run, read from its stored config: ship M and D, sea, sensors, sim.

    Every key of the wave, wind, current and bias nodes is listed, so options added later (the JONSWAP
    alpha, cut-offs) appear without changes here. The velocity source is ``sensors.velocity`` if the
    config has one; otherwise the law gets the true low-frequency nu (the paper's set-up, README).
    """
    from omegaconf import OmegaConf

    c = OmegaConf.create(config_yaml)
    ship, sea, sen, sim = c.ship, c.sea, c.sensors, c.sim
    velocity = sen.get("velocity", None) or "true low-frequency nu (no sensors.velocity key; paper's set-up)"
    return [
        f"ship `{ship.name}`: {ship.get('description', '')}; hydro_file: {ship.get('hydro_file') or 'none'}",
        f"  M (kg, kg m, kg m^2) = {_fmt(ship.M)}",
        f"  D (N s/m, N s, N m s) = {_fmt(ship.D)}",
        f"  wind areas: {_fmt(ship.get('wind', {}))}",
        f"sea `{sea.name}`: waves {_fmt(sea.waves)}",
        f"  wind {_fmt(sea.wind)} (speed m/s, direction deg; convention = what the direction means)",
        f"  current {_fmt(sea.current)} (m/s, deg towards); bias {_fmt(sea.bias)} (kN, kN m, s)",
        f"sensors `{sen.name}`: noise std {_fmt(sen.noise_std)} (m, m, deg), low-pass T {sen.lowpass_T} s "
        f"(eq. 34), notch {sen.notch} num {_fmt(sen.notch_num)} den {_fmt(sen.notch_den)} (eq. 35), "
        f"wave-frequency motion on the measurement: {sen.get('wave_motion')}",
        f"  velocity source of the law: {velocity}",
        f"sim: dt {sim.dt} s (RK4), log_dt {sim.log_dt} s, eta0 {_fmt(sim.eta0)} (m, m, deg), "
        f"settling band {_fmt(sim.get('settle_band'))} (m, m, deg)",
        f"controller `{c.controller.name}`: K1 {_fmt(c.controller.K1)}, K2 {_fmt(c.controller.K2)}, "
        f"Gamma {_fmt(c.controller.Gamma)}, sigma {_fmt(c.controller.sigma)}, width {c.controller.width}",
    ]


def effective_k1(config_yaml: str) -> list[float]:
    """The K1 a run used: ``controller.K1`` times ``controller.K1_scale`` (1 when the law has none)."""
    from omegaconf import OmegaConf

    ctl = OmegaConf.create(config_yaml).controller
    return [float(k) * float(ctl.get("K1_scale", 1.0)) for k in ctl.K1]


def kinematic_bound(config_yaml: str) -> tuple[float, list[float]]:
    """Lower bound on the settling time with the printed K1, per axis and overall (s).

    z1_dot = -K1 z1 + J z2 (Hu et al. 2019, eqs. 10-12): an error e0 enters a band b no sooner than
    ln(|e0| / b) / K1_i (README, known facts: 158 s for x on both examples).
    """
    from omegaconf import OmegaConf

    c = OmegaConf.create(config_yaml)
    axes = []
    k1s = effective_k1(config_yaml)
    for e0, ed, band, k1 in zip(c.sim.eta0, c.sim.eta_d, c.sim.settle_band, k1s, strict=True):
        err = abs(float(e0) - float(ed))
        axes.append(math.log(err / float(band)) / float(k1) if err > float(band) else 0.0)
    return max(axes), axes


def fidelity(runs: dict[str, list]) -> list[str]:
    models = sorted({r.attrs.get("wave_model", "unknown") for rs in runs.values() for r in rs})
    out = []
    for m in models:
        if m == "none":
            out.append("`none`: sea.waves.enabled is false, so no wave-frequency motion on the measurement "
                       "and no wave drift. The paper simulated JONSWAP waves through MSS. README physics "
                       "expects wave-frequency motion of about 1 cm (Ex. 1) and 6 cm (Ex. 2) and a mean "
                       "drift of 0.3 kN (Ex. 1) to 4.6 kN (Ex. 2) in sway or surge, small next to the bias "
                       "b(0) = 10 kN and the current. Missing waves are therefore not expected to explain "
                       "the Table 1 differences, but this report does not check that.")
        elif m.startswith("mss"):
            out.append(f"`{m}`: wave response and drift from an MSS vessel file (full plant fidelity).")
        else:
            out.append(f"`{m}`: dpexp's built-in approximation of the wave response and drift, not the "
                       "MSS tables (set ship.hydro_file for the MSS data).")
    return out
