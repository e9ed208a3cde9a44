"""The paper's claims (Hu, Du & Krstic 2019: abstract, Section 4 with Table 1, Theorem 1, conclusions),
one per line of ``claims.md``, each with a verdict computed by a rule from the report's runs.

The claims are worded from what README physics says the paper states. Each rule reads an
:class:`Evidence` (the Table 1 cells per seed, the Theorem 1 rows of :mod:`dpexp.apps.report.theorem1`,
the network-share rows of :mod:`dpexp.apps.report.network_share`) and returns ``(verdict, numbers)``:
``holds``, ``does not hold`` or ``holds only if ...``. A rule marked ``varies`` is evaluated again on
each one-at-a-time variant of the unknowns (:mod:`dpexp.apps.report.unknowns`, seed 0): a claim that
fails with the report's config but holds in some variants "holds only if" one of them is chosen.
Comparisons of the laws use the Monte Carlo paired difference (:func:`dpexp.apps.report.montecarlo.
paired`: significant at 95 %) where there are two seeds or more, else the sign of the one difference.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from dpexp.apps.report import cases as cs
from dpexp.apps.report import montecarlo as mc
from dpexp.apps.report import unknowns as un
from dpexp.apps.report.table1 import PAPER_TABLE1, ROWS_T1
from dpexp.io.atomic import atomic_write

BAND = {"north": 3.0, "east": 3.0, "yaw": 1.0}  # m, m, deg: Table 1's settling band (Hu et al. 2019)
ABOUT = 0.2  # "about 90 s": within 20 % of the paper's settling time
FACTOR = 1.5  # a mean deviation "reproduced": within a factor 1.5 of Table 1's
BASIS_CV = 0.1  # a network that represents a function of s: some basis output varies by >= 10 %
NN_PART = 0.1  # ... and its term supplies >= 10 % of the mean force in some DOF after settling
HR_PART = 0.5  # h_r "does the disturbance rejection": >= half the mean force in surge and sway
Values = dict[tuple[str, str], list[float]]  # (Table 1 row key, case key) -> one value per seed


@dataclass
class Evidence:
    """What the rules read: ``table`` (Table 1 and 1b cells per seed, table units: s, m, deg), the
    Theorem 1 rows and the network-share rows per case, and each unknowns variant's Table 1 cells."""

    table: Values
    theorem: dict[str, dict] = field(default_factory=dict)
    share: dict[str, list[dict]] = field(default_factory=dict)
    variants: dict[str, Values] = field(default_factory=dict)


@dataclass(frozen=True)
class Claim:
    """A claim: where the paper makes it, its wording, its rule, whether variants can rescue it."""

    source: str
    text: str
    rule: Callable[[Evidence], tuple[str, str]]
    varies: bool = False


def table_values(metrics: dict[str, list[dict[str, float]]]) -> Values:
    """:attr:`Evidence.table` from each case's /metrics per seed (SI; yaw converted to degrees)."""
    from dpexp.apps.report.table1 import ROWS_SETTLED

    return {(r.key, key): [m.get(r.key, math.nan) * r.scale for m in ms]
            for r in (*ROWS_T1, *ROWS_SETTLED) for key, ms in metrics.items()}


def evidence(metrics: dict[str, list[dict[str, float]]], theorem: dict[str, dict],
             share: dict[str, list[dict]], unknowns: un.Result | None = None) -> Evidence:
    """The :class:`Evidence` of a report: ``metrics`` per case and seed, the Theorem 1 and network-share
    rows, and ``unknowns`` (a :class:`dpexp.apps.report.unknowns.Result`) for the variants."""
    variants = {} if unknowns is None else {
        v.label if "=" in v.label else f"{v.choice}: {v.label}":
            {k: [x] for k, x in unknowns.cells[v.label].items()} for v in unknowns.variants()}
    return Evidence(table_values(metrics), theorem, share, variants)


def _mean(x: list[float]) -> float:
    ok = [v for v in x if math.isfinite(v)]
    return float(np.mean(ok)) if ok else math.nan


def _fmt(x: float, unit: str = "") -> str:
    return "never" if not math.isfinite(x) else f"{x:.4g}{' ' + unit if unit else ''}"


def _verdict(ok: bool) -> str:
    return "holds" if ok else "does not hold"


def regulation(ev: Evidence) -> tuple[str, str]:
    """Both examples: the proposed law settles in every seed and its after-settling mean |error| is
    inside the settling band (3 m, 3 m, 1 deg)."""
    ok, parts = True, []
    for ex in (1, 2):
        key = f"proposed_example{ex}"
        ts = ev.table[("settling_time", key)]
        dev = {a: _mean(ev.table[(f"mean_abs_{a}_settled", key)]) for a in BAND}
        ok &= all(math.isfinite(t) for t in ts) and all(dev[a] < BAND[a] for a in BAND)
        parts.append(f"Ex. {ex}: settles in {sum(map(math.isfinite, ts))}/{len(ts)} seeds at "
                     f"{_fmt(_mean(ts), 's')}, after settling {_fmt(dev['north'])} m / {_fmt(dev['east'])} m "
                     f"/ {_fmt(dev['yaw'])} deg")
    return _verdict(ok), "; ".join(parts) + " (band 3 m / 3 m / 1 deg)"


def settles_about(case: str, paper: float) -> Callable[[Evidence], tuple[str, str]]:
    """Settling within :data:`ABOUT` of the paper's time (``inf``: never settles, in every seed)."""
    def rule(ev: Evidence) -> tuple[str, str]:
        ts = ev.table[("settling_time", case)]
        if math.isinf(paper):
            never = sum(not math.isfinite(t) for t in ts)
            text = f"never in {never}/{len(ts)} seeds (mean {_fmt(_mean(ts), 's')})"
            return _verdict(never == len(ts)), text
        t = _mean(ts)
        ok = math.isfinite(t) and abs(t / paper - 1.0) <= ABOUT and all(map(math.isfinite, ts))
        return _verdict(ok), f"dpexp {_fmt(t, 's')} against the paper's {paper:g} s (tolerance {ABOUT:.0%})"
    return rule


def deviations_match(case: str) -> Callable[[Evidence], tuple[str, str]]:
    """The three mean deviations (whole run, Table 1) within a factor :data:`FACTOR` of the paper's."""
    i = [c.key for c in cs.CASES].index(case)

    def rule(ev: Evidence) -> tuple[str, str]:
        ratios = [_mean(ev.table[(r.key, case)]) / PAPER_TABLE1[r.key][i] for r in ROWS_T1[1:]]
        ok = all(math.isfinite(q) and 1.0 / FACTOR <= q <= FACTOR for q in ratios)
        return _verdict(ok), ("dpexp / paper = " + " / ".join(f"{q:.3g}" for q in ratios)
                              + f" (north / east / yaw; tolerance a factor {FACTOR:g})")
    return rule


def lower_than_baseline(row_key: str, ex: int) -> Callable[[Evidence], tuple[str, str]]:
    """The proposed law's value below the baseline's: the paired difference's interval below 0 (or the
    one difference, with one seed); a settling time that never comes is the larger."""
    i = ex - 1
    p_ratio = PAPER_TABLE1[row_key][i + 2] / PAPER_TABLE1[row_key][i]

    def rule(ev: Evidence) -> tuple[str, str]:
        a, b = ev.table[(row_key, f"proposed_example{ex}")], ev.table[(row_key, f"baseline_example{ex}")]
        ratio = _mean(b) / _mean(a)
        d = mc.paired(a, b)
        if d.n >= 2:
            ok, how = d.hi < 0.0, f"paired difference {d.mean:+.4g} [{d.lo:+.4g}, {d.hi:+.4g}], n = {d.n}"
        elif d.n == 1:
            ok, how = d.mean < 0.0, f"difference {d.mean:+.4g} (one seed)"
        else:
            ok = all(map(math.isfinite, a)) and not any(map(math.isfinite, b))
            how = "the baseline never settles" if ok else "too few finite values"
        return _verdict(ok), (f"{how}; baseline / proposed = {_fmt(ratio)} (paper {_fmt(p_ratio)}"
                              + (", the paper's own table has the baseline lower)" if p_ratio < 1 else ")"))
    return rule


def bounded(ev: Evidence) -> tuple[str, str]:
    """Theorem 1, eq. 32 along the proposed law's runs: V2a(t) below its bound at every sample."""
    rows = [ev.theorem[f"proposed_example{ex}"] for ex in (1, 2)]
    ok = all(r["holds"] and math.isfinite(r["V2a_end"]) for r in rows)
    return _verdict(ok), "; ".join(f"Ex. {ex}: max V2a / bound = {r['max_ratio']:.3g}, mu slack "
                                   f"{r['mu_slack']:.3g}" for ex, r in zip((1, 2), rows, strict=True))


def ultimate_bound(ev: Evidence) -> tuple[str, str]:
    """Theorem 1, eq. 33: the ultimate bound sqrt(C/mu) on ||z1|| of the run's gains inside the band."""
    from dpexp.apps.report.theorem1 import TARGET_Z1

    r = ev.theorem["proposed_example1"]
    text = (f"sqrt(C/mu) = {r['bound_z1']:.4g} m (Ex. 1; mu = {r['mu']:.3g} 1/s by {r['mu_by']}), "
            f"‖z1(T)‖ = {r['z1_end']:.3g} m")
    if r["bound_z1"] <= TARGET_Z1:
        return "holds", text
    return (f"holds only if sigma_i Gamma_i >= {r['sigma_gamma_needed']:.3g}, gamma1 >= "
            f"{r['gamma1_needed']:.3g} and rho <= {r['rho_needed']:.3g} (for a {TARGET_Z1:g} m bound; "
            "not the printed gains)"), text


def _after(ev: Evidence, key: str) -> list[dict]:
    return ev.share[key][3:]  # the after-settling (or second-half) window's three DOF rows


def network(ev: Evidence) -> tuple[str, str]:
    """The NN represents the unknown dynamics: its basis varies over the run (>= :data:`BASIS_CV`) and
    its term supplies >= :data:`NN_PART` of the mean force in some DOF after settling (both examples)."""
    ok, parts = True, []
    for ex in (1, 2):
        key = f"proposed_example{ex}"
        cv = max(r["beta_cv_max"] for r in ev.share[key][:3])
        part = [r["nn_of_tau"] for r in _after(ev, key)]
        ok &= cv >= BASIS_CV and max(part) >= NN_PART
        shares = " / ".join(f"{p:.0%}" for p in part)
        parts.append(f"Ex. {ex}: basis std/mean at most {cv:.2%}, network {shares} of the mean force")
    return _verdict(ok), "; ".join(parts) + " (surge / sway / yaw, after settling)"


def robust_term(ev: Evidence) -> tuple[str, str]:
    """h_r (eq. 24) supplies >= :data:`HR_PART` of the mean force in surge and sway after settling."""
    parts = {ex: [r["robust_of_tau"] for r in _after(ev, f"proposed_example{ex}")] for ex in (1, 2)}
    ok = all(p[0] >= HR_PART and p[1] >= HR_PART for p in parts.values())
    text = "; ".join(f"Ex. {ex}: h_r " + " / ".join(f"{x:.0%}" for x in p) for ex, p in parts.items())
    return _verdict(ok), text + " of the mean force (surge / sway / yaw, after settling)"


def _comparisons() -> list[Claim]:
    out = []
    for ex in (1, 2):
        for r in ROWS_T1:
            what = "settles sooner" if r.key == "settling_time" else f"has a smaller {r.label}"
            out.append(Claim(f"Sec. 4, Table 1 (Ex. {ex})", f"the proposed law {what} than the Du et al. "
                             "baseline", lower_than_baseline(r.key, ex), varies=True))
    return out


def claims() -> list[Claim]:
    """Every claim, in the paper's order: abstract, Theorem 1, Section 4 (Table 1), conclusions."""
    t = PAPER_TABLE1["settling_time"]
    return [
        Claim("abstract, conclusions", "the proposed law regulates position and heading to a small "
              "neighbourhood of the origin (both ships)", regulation),
        Claim("abstract, Theorem 1 (eq. 32)", "all closed-loop signals are bounded", bounded),
        Claim("Theorem 1 (eq. 33)", "‖z1‖ converges to a neighbourhood of radius sqrt(C/mu) that the "
              "design parameters make small", ultimate_bound),
        Claim("abstract", "the RBF network compensates the unknown dynamics", network),
        Claim("abstract (robust term, eqs. 24-25)", "the adaptive robust term rejects the unknown "
              "disturbance and approximation error", robust_term),
        Claim("Sec. 4, Table 1", f"the proposed law settles Example 1 within about {t[0]:g} s",
              settles_about("proposed_example1", t[0]), varies=True),
        Claim("Sec. 4, Table 1", f"the proposed law settles Example 2 in about {t[1]:g} s",
              settles_about("proposed_example2", t[1]), varies=True),
        Claim("Sec. 4, Table 1", f"the baseline settles Example 1 in about {t[2]:g} s",
              settles_about("baseline_example1", t[2]), varies=True),
        Claim("Sec. 4, Table 1", "the baseline never settles in Example 2",
              settles_about("baseline_example2", t[3]), varies=True),
        *[Claim("Sec. 4, Table 1", f"Table 1's mean deviations of {c.label}", deviations_match(c.key),
                varies=True) for c in cs.CASES],
        *_comparisons(),
    ]


def judge(claim: Claim, ev: Evidence) -> tuple[str, str]:
    """A claim's verdict and numbers; a failing ``varies`` claim names the variants in which it holds."""
    verdict, numbers = claim.rule(ev)
    if verdict != "does not hold" or not claim.varies:
        return verdict, numbers
    rescue = [label for label, table in ev.variants.items()
              if claim.rule(Evidence({**ev.table, **table}))[0] == "holds"]
    return (f"holds only if {' or '.join(rescue)} (one seed)" if rescue else verdict), numbers


def markdown(ev: Evidence) -> str:
    """claims.md: one table line per claim (source, claim, verdict, the numbers behind it)."""
    lines = ["| # | source | claim | verdict | numbers |", "|---|---|---|---|---|"]
    for i, c in enumerate(claims(), 1):
        verdict, numbers = judge(c, ev)
        lines.append(f"| {i} | {c.source} | {c.text} | **{verdict}** | {numbers} |")
    n = len(next(iter(ev.table.values()), []))
    return "\n".join(lines) + (f"\n\nFrom the report's runs ({n} seed(s) per case; Theorem 1 and the "
                               "network's share from seed 0); rules in `dpexp.apps.report.claims`.\n")


def write(out: Path, ev: Evidence) -> tuple[list[Path], list[str]]:
    """claims.md; return the file and report.md's section."""
    text = markdown(ev)
    head = "# The paper's claims (Hu, Du & Krstic 2019)\n\n"
    path = atomic_write(Path(out) / "claims.md", lambda tmp: tmp.write_text(head + text))
    return [path], ["## The paper's claims, judged by the runs", "", text]
