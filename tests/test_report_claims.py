"""Tests of the report's claims and unknowns (issue 15, items 4 and 5): synthetic cells where each rule
must flip its verdict, the distance against hand values, the search plan, the tornado spans, and the
files a report writes."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest

from dpexp.apps.report import cases, claims, tornado, unknowns_section
from dpexp.apps.report import unknowns as un
from dpexp.apps.report.table1 import PAPER_TABLE1, ROWS_SETTLED, ROWS_T1

KEYS = [c.key for c in cases.CASES]


def _table(scale: float = 1.0, seeds: int = 5) -> claims.Values:
    """Every Table 1 / 1b cell at the paper's value times ``scale`` (a small seed-to-seed spread); the
    after-settling deviations at a tenth of the paper's."""
    rng = np.random.default_rng(0)
    out: claims.Values = {}
    for i, key in enumerate(KEYS):
        for r in ROWS_T1:
            v = PAPER_TABLE1[r.key][i] * scale
            out[(r.key, key)] = list(v * (1 + 1e-3 * rng.standard_normal(seeds))) if math.isfinite(v) \
                else [math.nan] * seeds
        for r in ROWS_SETTLED:
            out[(r.key, key)] = [0.1 * PAPER_TABLE1[r.paper_key][i]] * seeds
    return out


def _share(nn: float, robust: float, cv: float) -> list[dict]:
    row = {"beta_cv_max": cv, "nn_of_tau": nn, "robust_of_tau": robust}
    return [dict(row) for _ in range(6)]


def _theorem(bound: float, holds: bool = True) -> dict:
    return {"holds": holds, "V2a_end": 1.0, "max_ratio": 0.9, "mu_slack": 2.0, "bound_z1": bound, "mu": 5e-5,
            "mu_by": "sigma_3 Gamma_3 / 2", "z1_end": 0.2, "sigma_gamma_needed": 0.024, "gamma1_needed": 1e10,
            "rho_needed": 0.05}


def test_settling_rule_flips_and_a_variant_rescues_it() -> None:
    rule = claims.settles_about("proposed_example1", 90.0)
    table = _table()
    assert rule(claims.Evidence(table))[0] == "holds"
    table[("settling_time", "proposed_example1")] = [166.0] * 5  # beyond 20 % of 90 s
    claim = claims.Claim("Table 1", "about 90 s", rule, varies=True)
    assert claims.judge(claim, claims.Evidence(table)) [0] == "does not hold"
    rescue = {"K1: 2": {("settling_time", "proposed_example1"): [95.0]},
              "other": {("settling_time", "proposed_example1"): [150.0]}}
    assert claims.judge(claim, claims.Evidence(table, variants=rescue))[0] == "holds only if K1: 2 (one seed)"
    never = claims.settles_about("baseline_example2", math.inf)
    assert never(claims.Evidence(table))[0] == "holds"
    table[("settling_time", "baseline_example2")] = [math.nan, 500.0, math.nan, math.nan, math.nan]
    assert never(claims.Evidence(table))[0] == "does not hold"


def test_comparison_rule_follows_the_paired_interval() -> None:
    rule = claims.lower_than_baseline("mean_abs_north", 1)
    table = _table()  # the paper's values: proposed 0.579 m, baseline 1.2415 m
    verdict, numbers = rule(claims.Evidence(table))
    assert verdict == "holds" and "baseline / proposed = 2.14" in numbers and "(paper 2.144)" in numbers
    a, b = table[("mean_abs_north", "proposed_example1")], table[("mean_abs_north", "baseline_example1")]
    table[("mean_abs_north", "proposed_example1")], table[("mean_abs_north", "baseline_example1")] = b, a
    assert rule(claims.Evidence(table))[0] == "does not hold"
    table[("mean_abs_north", "baseline_example1")] = [v + 0.01 * (-1) ** k for k, v in enumerate(b)]
    assert rule(claims.Evidence(table))[0] == "does not hold"  # no significant difference
    settle = claims.lower_than_baseline("settling_time", 2)
    assert settle(claims.Evidence(_table()))[0] == "holds"  # the baseline never settles (paper: never)
    yaw = claims.lower_than_baseline("mean_abs_yaw", 1)(claims.Evidence(_table()))
    assert yaw[0] == "does not hold" and "the paper's own table has the baseline lower" in yaw[1]


def test_regulation_theorem_and_network_rules_flip() -> None:
    table = _table()
    assert claims.regulation(claims.Evidence(table))[0] == "holds"
    table[("mean_abs_yaw_settled", "proposed_example2")] = [1.5] * 5  # outside the 1 deg band
    assert claims.regulation(claims.Evidence(table))[0] == "does not hold"
    small, large = {k: _theorem(2.0) for k in KEYS}, {k: _theorem(1.2e4) for k in KEYS}
    assert claims.ultimate_bound(claims.Evidence(table, small))[0] == "holds"
    assert claims.ultimate_bound(claims.Evidence(table, large))[0].startswith("holds only if sigma_i Gamma_i")
    assert claims.bounded(claims.Evidence(table, small))[0] == "holds"
    assert claims.bounded(claims.Evidence(table, {**small, "proposed_example2": _theorem(2.0, False)}))[0] \
        == "does not hold"
    works = {k: _share(0.6, 0.3, 0.5) for k in KEYS}
    constant = {k: _share(0.6, 0.3, 0.02) for k in KEYS}  # the basis barely moves: a bias estimate
    assert claims.network(claims.Evidence(table, share=works))[0] == "holds"
    assert claims.network(claims.Evidence(table, share=constant))[0] == "does not hold"
    assert claims.robust_term(claims.Evidence(table, share=works))[0] == "does not hold"
    assert claims.robust_term(claims.Evidence(table, share={k: _share(0.1, 0.7, 0.5) for k in KEYS}))[0] \
        == "holds"


def test_deviation_rule_and_the_whole_table(tmp_path: Path) -> None:
    rule = claims.deviations_match("proposed_example2")
    assert rule(claims.Evidence(_table()))[0] == "holds"
    assert rule(claims.Evidence(_table(2.0)))[0] == "does not hold"  # a factor 2 > 1.5
    ev = claims.Evidence(_table(), {k: _theorem(2.0) for k in KEYS}, {k: _share(0.6, 0.7, 0.5) for k in KEYS})
    files, section = claims.write(tmp_path, ev)
    lines = [ln for ln in files[0].read_text().splitlines() if ln.startswith("| ") and ln[2].isdigit()]
    assert len(lines) == len(claims.claims()) and all("**holds" in ln or "**does not" in ln for ln in lines)
    assert section[0].startswith("## ")


def _cells(factor: float) -> dict[tuple[str, str], float]:
    return {(r.key, c.key): un.paper(r.key, c.key) * factor for r, c in un.CELLS}


def test_distance_against_hand_values() -> None:
    assert un.distance(_cells(1.0)) == 0.0
    # 15 finite cells off by a factor e, the never-never cell counts 0
    assert un.distance(_cells(math.e)) == pytest.approx(math.sqrt(15 / 16))
    cells = _cells(1.0)
    cells[("settling_time", "baseline_example2")] = 600.0  # settles where the paper never does
    assert un.distance(cells) == pytest.approx(un.NEVER_PENALTY / 4)
    metrics = {"proposed_example1": {"mean_abs_north": 2.0, "mean_abs_north_settled": 0.5}}
    assert un.cell_values(metrics, "settled")[("mean_abs_north", "proposed_example1")] == 0.5
    metrics["proposed_example1"]["mean_abs_north_settled"] = math.nan  # never settled: the whole run
    assert un.cell_values(metrics, "settled")[("mean_abs_north", "proposed_example1")] == 2.0


def test_centre_box_read_as_eta_nu() -> None:
    low, high = un.box_as_eta_nu([-2, -2, -0.1, -2, -2, -0.02], [20, 20, 0.2, 1, 1, 0.01], [0.5, 1.0, 2.0])
    assert low == "controller.center_low=[-2,-2,-0.02,-0.5,-1,-0.02]"
    assert high == "controller.center_high=[1,1,0.01,1,2,0.04]"


def _result() -> un.Result:
    """A synthetic analysis: choice 'big' moves every cell by 2x, 'mid' by 1.2x, 'small' by 1.01x."""
    choices = [un.Choice(n, "k", "d", tuple(un.Variant(n, f"{n} {i}", (f"{n}={i}",)) for i in range(2)))
               for n in ("small", "big", "mid", "tiny")]
    choices.append(un.Choice("window", "post", "run", (un.Variant("window", "after", window="settled"),)))
    res = un.Result(choices, {un.DEFAULT.label: _cells(1.0)})
    factors = {"small": 1.01, "big": 2.0, "mid": 1.2, "tiny": 1.001, "window": 0.5}
    for c in choices:
        for i, v in enumerate(c.variants):
            res.cells[v.label] = _cells(factors[c.name] ** (1 + i))
    return res


def test_search_combines_the_most_influential_choices() -> None:
    res = _result()
    plan = un.search_plan(res)
    names = {part.split(" ")[0] for v in plan for part in v.label.split(" + ")}
    assert names == {"big", "mid", "small", "after"}  # the three largest run choices and the window
    assert all(" + " in v.label for v in plan)  # single choices are the one-at-a-time runs
    # big: 2 variants, mid and small: 1, the window: 1 -> 3 * 2 * 2 * 2 combinations, minus 1 + 5 singles
    assert len(plan) == 3 * 2 * 2 * 2 - 1 - 5
    assert {"big=0", "mid=0", "small=0"} <= {o for v in plan for o in v.overrides}
    assert un.search_plan(res) == plan  # deterministic: a rerun plans the same runs
    res.combos = plan
    res.cells.update({v.label: _cells(1.3) for v in plan})
    res.cells[un.DEFAULT.label] = _cells(1.5)
    res.cells["big 0 + mid 0"] = _cells(1.0)  # the paper's table exactly
    assert res.closest().label == "big 0 + mid 0"


def test_tornado_spans_and_csv(tmp_path: Path) -> None:
    res = _result()
    names, bars = tornado.spans(res)
    assert names[:3] == ["big", "window", "mid"]  # by influence: ln 4, ln 2, ln 1.44
    lo, hi, _ = bars[("mean_abs_north", "proposed_example1")][0]
    assert (lo, hi) == (0.0, pytest.approx(300.0))  # 2x and 4x: +100 % and +300 %
    assert bars[("settling_time", "baseline_example2")][0] == (0.0, 0.0, "")  # never in both
    assert bars[("mean_abs_yaw", "proposed_example2")][1] == (pytest.approx(-50.0), 0.0, "")
    res.cells["big 1"] = {**res.cells["big 1"], ("settling_time", "proposed_example1"): math.nan}
    assert tornado.spans(res)[1][("settling_time", "proposed_example1")][0][2] == "big 1: never"
    path = unknowns_section.write_csv(tmp_path / "unknowns.csv", res, 1000.0)
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 16 * (1 + len(res.variants()))
    big = [r for r in rows if r["variant"] == "big 0" and r["index"] == "mean_abs_east"]
    assert float(big[0]["rel_delta"]) == pytest.approx(1.0) and float(big[0]["distance"]) > 0


def test_the_report_writes_claims_and_unknowns(report_dir: Path) -> None:
    text = (report_dir / "claims.md").read_text()
    assert sum(ln.startswith("| ") and ln[2].isdigit() for ln in text.splitlines()) == len(claims.claims())
    with open(report_dir / "unknowns.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    variants = {r["variant"] for r in rows}
    assert un.DEFAULT.label in variants and "K1_scale=2" in variants and "after settling" in variants
    assert all(sum(r["variant"] == v for r in rows) == 16 for v in variants)
    assert (report_dir / "fig_unknowns.png").stat().st_size > 10000
    assert (report_dir / "fig_unknowns.pdf").is_file()
    assert (report_dir / "unknowns" / "controller.K1_scale=2" / "proposed_example1" / "run.h5").is_file()
    assert "## The unknowns" in (report_dir / "report.md").read_text()


def test_value_overrides_set_on_a_copy_equal_composing_them() -> None:
    from dpexp.apps.report import overrides
    from dpexp.io.store import config_text

    own = tuple(cases.overrides(cases.CASES[1], 60.0, 0))
    box = un.box_as_eta_nu([-2, -2, -0.1, -2, -2, -0.02], [20, 20, 0.2, 1, 1, 0.01], [0.012, 0.015, 0.02])
    values = ["sea.bias.T=[100,100,100]", "ship.hydro_file=null", "sea.wind.convention=from", *box]
    fast = overrides.set_values(overrides.compose_case(own, (), ())[1], values)
    slow = overrides.compose_case(own, (), tuple(values))[1]
    assert config_text(fast) == config_text(slow)
    assert list(fast.sea.bias.T) == [100, 100, 100] and fast.ship.hydro_file is None
