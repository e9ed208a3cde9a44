"""The modelling choices the paper does not fix, one at a time, and their effect on every cell of Table 1
(Hu, Du & Krstic 2019, Table 1); then the combination that comes closest to the paper's Table 1.

Each choice (:func:`choices`) is a config key or a post-processing step with the report's value and
one or more alternatives. A variant is the report's config (with the user's overrides) plus the
variant's own overrides (they win), run for the paper's four cases at seed 0 through the report's
batched path (:func:`dpexp.apps.report.batched.run_jobs`) into ``<out>/unknowns/<variant>/<case>/``
and reused when its stored config matches; the report's default is Table 1's own runs. A
post-processing variant (the mean-deviation window) reads the default runs again.

Distance to the paper (:func:`distance`): the root mean square over the 16 cells of Table 1 of
ln(dpexp / paper); a settling time that never comes on both sides counts 0, on one side only
:data:`NEVER_PENALTY` (a factor of 10). 0 is the paper's table exactly; 0.69 is a factor of 2 on
average. The search (:func:`search_plan`) combines the :data:`SEARCH_CHOICES` most influential
run choices (each with its report value and its best one or two variants) with every post-processing
choice, and reports the closest combination. It is an analysis: nothing here changes a default.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

from dpexp.apps.report import cases as cs
from dpexp.apps.report.table1 import PAPER_TABLE1, ROWS_T1

NEVER_PENALTY = math.log(10.0)  # |ln ratio| of a settling time that never comes on one side only
SEARCH_CHOICES = 3  # run choices combined by the search (the most influential)
CELLS = tuple((row, case) for row in ROWS_T1 for case in cs.CASES)  # Table 1's 16 cells


@dataclass(frozen=True)
class Variant:
    """One configuration of the analysis: the overrides added to the report's, its horizon (None: the
    report's) and its mean-deviation window (``run``: whole run, Table 1; ``settled``: Table 1b)."""

    choice: str
    label: str
    overrides: tuple[str, ...] = ()
    duration: float | None = None
    window: str = "run"

    @property
    def runs(self) -> bool:
        """Whether the variant needs runs of its own (not the default runs)."""
        return bool(self.overrides) or self.duration is not None

    def slug(self) -> str:
        """Its directory under ``<out>/unknowns/`` (:func:`dpexp.apps.report.overrides.out_name`)."""
        from dpexp.apps.report.overrides import out_name

        extra = [f"report.duration={self.duration:g}"] if self.duration is not None else []
        return out_name([*self.overrides, *extra])


@dataclass(frozen=True)
class Choice:
    """A modelling choice: its name, the keys that express it, the report's value, the alternatives."""

    name: str
    keys: str
    default: str
    variants: tuple[Variant, ...]


DEFAULT = Variant("report default", "report default")


def box_as_eta_nu(low: list[float], high: list[float], k1: list[float]) -> tuple[str, str]:
    """The centre box (Hu et al. 2019, Sec. 4.1) read as ranges of [eta; nu] (README, known facts): its
    last three ranges are nu's, used for s = [nu; alpha1_dot] with alpha1_dot ~ -K1 nu (eq. 15 at
    small r) for the other three; returns the ``controller.center_low/high`` overrides."""
    nu_lo, nu_hi = low[3:], high[3:]
    a_lo = [min(-k * a, -k * b) for k, a, b in zip(k1, nu_lo, nu_hi, strict=True)]
    a_hi = [max(-k * a, -k * b) for k, a, b in zip(k1, nu_lo, nu_hi, strict=True)]
    fmt = lambda v: "[" + ",".join(f"{x:.6g}" for x in v) + "]"  # noqa: E731
    return f"controller.center_low={fmt([*nu_lo, *a_lo])}", f"controller.center_high={fmt([*nu_hi, *a_hi])}"


def choices(base) -> list[Choice]:
    """The choices the paper does not fix (README, known facts; physics.md), with their alternatives.

    Parameters
    ----------
    base : DictConfig
        The report's composed config of the proposed law, Example 1 (its centre box, K1, bias and
        horizon give the report values).
    """
    ctl, bias = base.controller, base.sea.bias
    t_b, std = [float(v) for v in bias.T], [float(v) for v in bias.std]
    vec = lambda v: "[" + ",".join(f"{x:g}" for x in v) + "]"  # noqa: E731
    box = box_as_eta_nu(list(ctl.center_low), list(ctl.center_high), list(ctl.K1))
    dur = float(base.sim.duration)

    def one(name: str, keys: str, default: str, *alts: tuple[str, tuple[str, ...]]) -> Choice:
        return Choice(name, keys, default, tuple(Variant(name, lab, ov) for lab, ov in alts))

    return [
        one("K1 scale", "controller.K1_scale", f"{float(ctl.K1_scale):g} (printed K1, Sec. 4.1)",
            *((f"K1_scale={s:g}", (f"controller.K1_scale={s:g}",)) for s in (1.5, 2.0, 2.5))),
        one("bias time constant", "sea.bias.T", f"{vec(t_b)} s",
            ("T_b / 10", (f"sea.bias.T={vec([v / 10 for v in t_b])}",)),
            ("T_b x 10", (f"sea.bias.T={vec([v * 10 for v in t_b])}",))),
        one("bias intensity", "sea.bias.std", f"{vec(std)} kN, kN, kN m",
            ("no bias noise", ("sea.bias.std=[0,0,0]",)),
            ("bias std x 3", (f"sea.bias.std={vec([v * 3 for v in std])}",))),
        one("wind convention", "sea.wind.convention", str(base.sea.wind.convention),
            ("wind from the angle", ("sea.wind.convention=from",))),
        Choice("horizon", "report.duration", f"{dur:g} s", tuple(
            Variant("horizon", f"{d:g} s", (), d) for d in (0.6 * dur, 2.0 * dur))),
        Choice("mean-deviation window", "post-processing (mean_abs_*_settled)", "the whole run", (
            Variant("mean-deviation window", "after settling", window="settled"),)),
        one("velocity the law sees", "observer, controller.velocity", f"{str(ctl.velocity).lower()} (LF nu)",
            ("observer's nu_hat", ("observer=passive", "controller.velocity=observer"))),
        one("wave tables", "ship.hydro_file", "MSS tables (shipped vessel)",
            ("built-in approximation", ("ship.hydro_file=null",))),
        one("damping", "ship.matrices", str(base.ship.matrices) + " (LF design M, D)",
            ("MSS DP block", ("ship.matrices=dp_block",))),
        one("RBF centre box", "controller.center_low, controller.center_high", "ranges of s",
            ("ranges of [eta; nu]", box)),
    ]


@dataclass
class Result:
    """The analysis: the choices, each variant's 16 cells (``cells[label]``), the combinations tried, the
    jobs and the jobs this call ran."""

    choices: list[Choice]
    cells: dict[str, dict[tuple[str, str], float]] = field(default_factory=dict)
    combos: list[Variant] = field(default_factory=list)
    jobs: list = field(default_factory=list)
    ran: list = field(default_factory=list)

    def variants(self) -> list[Variant]:
        return [v for c in self.choices for v in c.variants]

    def closest(self) -> Variant:
        """The variant or combination with the smallest distance (the default if none is closer)."""
        return min([DEFAULT, *self.variants(), *self.combos], key=lambda v: distance(self.cells[v.label]))


def cell_values(metrics: dict[str, dict[str, float]], window: str = "run") -> dict[tuple[str, str], float]:
    """Table 1's 16 cells (s, m, m, deg; NaN for a settling time that never came) from each case's
    /metrics; ``window="settled"`` takes the after-settling means, the whole run's where a run never
    settles."""
    out = {}
    for row, case in CELLS:
        m = metrics.get(case.key, {})
        value = m.get(row.key, math.nan)
        if window == "settled" and row.key != "settling_time":
            value = m.get(row.key + "_settled", math.nan)
            value = value if math.isfinite(value) else m.get(row.key, math.nan)
        out[(row.key, case.key)] = value * row.scale
    return out


def paper(row_key: str, case_key: str) -> float:
    """The paper's value of a cell (Hu et al. 2019, Table 1; inf = never)."""
    return PAPER_TABLE1[row_key][[c.key for c in cs.CASES].index(case_key)]


def log_error(ours: float, ref: float) -> float:
    """ln(ours / ref) of one cell; 0 if both never settle, :data:`NEVER_PENALTY` if one does not."""
    ours_never, ref_never = not math.isfinite(ours), not math.isfinite(ref)
    if ours_never or ref_never:
        return 0.0 if ours_never == ref_never else NEVER_PENALTY
    return math.log(ours / ref)


def distance(cells: dict[tuple[str, str], float]) -> float:
    """RMS over Table 1's cells of ln(dpexp / paper) (:func:`log_error`)."""
    errs = [log_error(cells[(r.key, c.key)], paper(r.key, c.key)) for r, c in CELLS]
    return math.sqrt(sum(e * e for e in errs) / len(errs))


def influence(variant: dict[tuple[str, str], float], default: dict[tuple[str, str], float]) -> float:
    """RMS over the cells of ln(variant / default) (:func:`log_error` with the default as reference)."""
    errs = [log_error(variant[k], default[k]) for k in variant]
    return math.sqrt(sum(e * e for e in errs) / len(errs))


def _merge(parts: list[Variant]) -> Variant:
    """One variant made of several choices' variants (their overrides, horizon and window)."""
    ov = tuple(o for p in parts for o in p.overrides)
    dur = next((p.duration for p in parts if p.duration is not None), None)
    win = next((p.window for p in parts if p.window != "run"), "run")
    label = " + ".join(p.label for p in parts if p is not DEFAULT) or DEFAULT.label
    return Variant("combination", label, ov, dur, win)


def search_plan(result: Result) -> list[Variant]:
    """The combinations to try: the :data:`SEARCH_CHOICES` run choices of largest influence (the first
    with its report value and its two closest variants, the others with their closest one) times every
    post-processing choice (report value or variant); single-choice ones are left out (already run)."""
    default = result.cells[DEFAULT.label]
    ranked = sorted((c for c in result.choices if c.variants[0].runs),
                    key=lambda c: -max(influence(result.cells[v.label], default) for v in c.variants))
    axes = []
    for i, c in enumerate(ranked[:SEARCH_CHOICES]):
        best = sorted(c.variants, key=lambda v: distance(result.cells[v.label]))
        axes.append([DEFAULT, *best[:2 if i == 0 else 1]])
    axes += [[DEFAULT, *c.variants] for c in result.choices if not c.variants[0].runs]
    combos = []
    for parts in itertools.product(*axes):
        chosen = [p for p in parts if p is not DEFAULT]
        if len(chosen) >= 2:
            combos.append(_merge(chosen))
    return combos
