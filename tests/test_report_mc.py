"""Tests of the report's config overrides and of its Monte Carlo Table 1 (issue 15, items 2 and 3)."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest
from omegaconf import OmegaConf

from dpexp.apps.report import cases, mc_table, overrides
from dpexp.apps.report import montecarlo as mc
from dpexp.apps.report.args import DEFAULT_OUT, parse_report_args
from dpexp.apps.report.main import main, run_report
from dpexp.io.store import read_header
from tests.report_helpers import DURATION, copy_report

# on one pytest-xdist worker: the session's short report (conftest.report_dir) is made once
pytestmark = pytest.mark.xdist_group("report")

T_975_3 = 3.182446305284263  # Student's t, 97.5 % quantile, 3 degrees of freedom (printed tables)


def _rows(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def test_statistics_against_a_hand_computation() -> None:
    s = mc.summarize([1.0, 2.0, 3.0, 4.0])
    std = math.sqrt(5.0 / 3.0)  # sum of squares 5, n - 1 = 3
    assert (s.mean, s.std, s.n, s.n_nan) == (2.5, pytest.approx(std), 4, 0)
    assert (s.lo, s.hi) == (pytest.approx(2.5 - T_975_3 * std / 2), pytest.approx(2.5 + T_975_3 * std / 2))
    d = mc.paired([1.0, 2.0, 3.0, 4.0], [2.0, 2.0, 5.0, 5.0])  # differences -1, 0, -2, -1
    half = T_975_3 * math.sqrt(2.0 / 3.0) / 2
    assert (d.mean, d.n, d.lo, d.hi) == (-1.0, 4, pytest.approx(-1 - half), pytest.approx(-1 + half))
    assert d.verdict == "no significant difference"
    assert mc.paired([1.0, 1.1, 0.9, 1.0], [2.0, 2.0, 2.0, 2.0]).verdict == "proposed lower (significant)"
    assert mc.paired([3.0, 3.1, 2.9], [2.0, 2.0, 2.0]).verdict == "baseline lower (significant)"
    never = mc.summarize([math.nan, 2.0, 4.0])  # a settling time that never came: counted, left out
    assert (never.mean, never.n, never.n_nan) == (3.0, 3, 1)
    one = mc.paired([math.nan, 1.0, 2.0], [1.0, math.nan, 3.0])
    assert one.n == 1 and math.isnan(one.lo) and one.verdict.startswith("n/a")


def test_table_lines_from_synthetic_metrics(tmp_path: Path) -> None:
    rng = np.random.default_rng(1)
    metrics = {c.key: [{"settling_time": 100.0 + 10 * (c.law == "baseline") + rng.normal(),
                        "mean_abs_north": 0.5, "mean_abs_yaw": math.radians(0.2) * (1 + 0.01 * k)}
                       for k in range(5)] for c in cases.CASES}
    lines = mc_table.compute(metrics)
    assert len(lines) == 2 * len(mc_table.ROWS)
    first = lines[0]
    vals = [m["settling_time"] for m in metrics["proposed_example1"]]
    diffs = np.subtract(vals, [m["settling_time"] for m in metrics["baseline_example1"]])
    assert first.row.key == "settling_time" and first.proposed.mean == pytest.approx(np.mean(vals))
    assert first.diff.mean == pytest.approx(diffs.mean()) and first.diff.verdict.startswith("proposed lower")
    yaw = next(ln for ln in lines if ln.row.key == "mean_abs_yaw")
    assert yaw.proposed.mean == pytest.approx(0.2 * 1.02)  # degrees in the table, radians in the files
    files, _ = mc_table.write(tmp_path, metrics, "MC")
    rows = _rows(files[0])
    assert len(rows) == len(lines) and rows[0]["verdict"] == first.diff.verdict
    assert float(rows[0]["diff_ci_low"]) == pytest.approx(first.diff.lo)
    assert "proposed − baseline [CI]" in files[1].read_text()


def test_spread_is_seeded_bounded_and_shared_by_the_laws() -> None:
    a, b = mc.spread_offset(3, [2.0, 2.0, 5.0]), mc.spread_offset(3, [2.0, 2.0, 5.0])
    assert np.array_equal(a, b) and np.all(np.abs(a) <= [2.0, 2.0, 5.0])
    assert not np.array_equal(a, mc.spread_offset(4, [2.0, 2.0, 5.0]))
    assert mc.parse_spread("[1,2,3]") == (1.0, 2.0, 3.0)
    for bad in ("[1,2]", "[1,-2,3]", "x", "[1,2,nan]"):
        with pytest.raises(ValueError, match="report.spread.eta0"):
            mc.parse_spread(bad)
    jobs = mc.plan(Path("out"), DURATION, 2, (2.0, 2.0, 5.0))
    eta0 = {(j.case.example, j.case.law, j.seed): list(OmegaConf.create(j.resolved).sim.eta0) for j in jobs}
    for ex in (1, 2):
        assert eta0[(ex, "proposed", 1)] == eta0[(ex, "baseline", 1)] != eta0[(ex, "proposed", 0)]
    assert all(j.path.parts[-3] == "spread" for j in jobs)


def test_a_seed_set_on_the_config_is_the_composed_one() -> None:
    from dpexp.apps.api import compose
    from dpexp.io.store import config_text

    case = cases.CASES[1]
    own = tuple(cases.overrides(case, DURATION, 0))
    _, base = overrides.compose_case(own, case.feed, ("controller.K1_scale=2",))
    ours = config_text(overrides.with_seed(base, 3, [21.0, 19.5, 12.0]))
    theirs = config_text(compose([*cases.overrides(case, DURATION, 3), "controller.K1_scale=2",
                                  "sim.eta0=[21.0,19.5,12.0]"]))
    assert ours == theirs


def test_out_dir_names_the_overrides() -> None:
    assert overrides.out_name(["controller.K1_scale=2"]) == "controller.K1_scale=2"
    assert overrides.out_name(["sensors=ideal", "sim.eta0=[1, 2,3]"]) == "sensors=ideal,sim.eta0=_1,_2,3"
    long = [f"controller.K1=[{k},1,1]" for k in range(20)]
    name = overrides.out_name(long)
    assert len(name) == overrides.MAX_NAME and name != overrides.out_name(long[:-1])
    opts = parse_report_args(["controller.K1_scale=2", f"report.duration={DURATION:g}"])
    assert opts["out"] == DEFAULT_OUT / "controller.K1_scale=2"
    assert opts["overrides"] == ["controller.K1_scale=2"]
    assert opts["seeds"] == mc.DEFAULT_SEEDS >= 20
    assert parse_report_args([])["out"] == DEFAULT_OUT


@pytest.mark.parametrize("arg,field", [
    ("controller.K1_scale=-1", "controller.K1_scale"), ("nosuch.key=1", "nosuch"),
    ("sensors=nope", "sensors"), ("controller=pid", "controller"), ("sim.seed=2", "sim.seed"),
    ("controller.K1_scale=1,2", "controller.K1_scale"),
    ("sea.bias.T=abc", "sea.bias.T"), ("report.spread.eta0=[1,2]", "report.spread.eta0"),
])
def test_a_bad_override_is_one_line_exit_2_and_no_files(arg: str, field: str, tmp_path: Path, capsys) -> None:
    out = tmp_path / "out"
    assert main([f"report.out={out}", arg]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"dpexp report: error: {field}") and len(err.splitlines()) == 1, err
    assert not out.exists()


def test_overrides_reach_the_stored_config(tmp_path: Path) -> None:
    """Each case gets the overrides it has the key for; the PID has no K1_scale; the run goes through
    the batched path and is reused the second time."""
    from dpexp.apps.report.thrusters import ALL_CASES

    pick = (cases.CASES[0], next(c for c in ALL_CASES if c.key == "pid_observer_example1"))
    extra = ("controller.K1_scale=2", "sensors=ideal", "sea.bias.T=[500,500,500]")
    jobs, ran = cases.ensure_runs(tmp_path, DURATION, 1, progress=False, cases=pick, extra=extra)
    assert len(ran) == 2
    for job in jobs:
        head = read_header(job.path)
        cfg = OmegaConf.create(head.config)
        assert cfg.sensors.name == "ideal" and list(cfg.sea.bias.T) == [500, 500, 500]
        assert "sensors=ideal" in head.overrides
    proposed, pid = (OmegaConf.create(read_header(j.path).config) for j in jobs)
    assert proposed.controller.K1_scale == 2.0 and "K1_scale" not in pid.controller
    assert cases.ensure_runs(tmp_path, DURATION, 1, progress=False, cases=pick, extra=extra)[1] == []


def test_monte_carlo_runs_are_batched_and_reused(report_dir: Path, tmp_path: Path) -> None:
    out = copy_report(report_dir, tmp_path)
    jobs, ran = mc.ensure(out, DURATION, 2)
    assert len(jobs) == 8 and sorted(j.case.key for j in ran) == sorted(c.key for c in cases.CASES)
    assert all(j.seed == 1 for j in ran)  # seed 0 is Table 1's run
    before = [j.path.stat().st_mtime_ns for j in jobs]
    assert mc.ensure(out, DURATION, 2)[1] == [] and [j.path.stat().st_mtime_ns for j in jobs] == before
    assert read_header(jobs[1].path).overrides[-1] == "sim.seed=1"


@pytest.mark.slow
def test_monte_carlo_table_bands_and_reuse(report_dir: Path, tmp_path: Path) -> None:
    out = copy_report(report_dir, tmp_path)
    run_report(out, DURATION, 3, progress=False)
    rows = _rows(out / "table1_mc.csv")
    assert len(rows) == 2 * len(mc_table.ROWS) and all(r["n_seeds"] == "3" for r in rows)
    north = next(r for r in rows if r["example"] == "1" and r["index"] == "mean_abs_north")
    vals = [read_header(mc.run_path(out, cases.CASES[0], k, (0, 0, 0))).metrics["mean_abs_north"]
            for k in range(3)]
    assert float(north["proposed_mean"]) == pytest.approx(np.mean(vals))
    assert float(north["proposed_std"]) == pytest.approx(np.std(vals, ddof=1))
    t1 = {(r["table"], r["index"], r["case"]): r for r in _rows(out / "table1.csv")}
    assert t1[("table1", "mean_abs_north", "proposed_example1")]["n_runs"] == "1"  # Table 1: seed 0
    text = (out / "report.md").read_text()
    assert "## Monte Carlo Table 1 (3 seeds)" in text and "This call ran 8 of 29 runs" in text
    assert (out / ".fig1.inputs").read_text().startswith("3 seeds")
    newest_run = (out / "proposed_example1" / "seed_2" / "run.h5").stat().st_mtime
    assert (out / "fig1.png").stat().st_mtime > newest_run
    before = {p: p.stat().st_mtime_ns for p in out.rglob("seed_*/run.h5")}
    run_report(out, DURATION, 3, progress=False)
    assert {p: p.stat().st_mtime_ns for p in out.rglob("seed_*/run.h5")} == before
    assert "This call ran 0 of 29 runs" in (out / "report.md").read_text()


def test_figure_bands_are_drawn(report_dir: Path, tmp_path: Path) -> None:
    import matplotlib.collections as mcoll
    import matplotlib.pyplot as plt

    from dpexp import load_run
    from dpexp.apps.report import figures, mc_bands

    paths = [report_dir / "proposed_example1" / "run.h5"] * 2
    band, n = mc_bands.band(paths)
    assert n == 2 and set(band) == set(figures.PANELS) and np.all(band["B"][1] == 0.0)
    runs = {law: load_run(report_dir / f"{law}_example1") for law in ("proposed", "baseline")}
    fig = figures.build_figure(runs, ["info"], {"proposed": band})
    panels = [sub for row in fig.subfigs for sub in row.subfigs][:5]  # three rows of two; the sixth: info
    for sub in panels:
        assert any(isinstance(c, mcoll.PolyCollection) for c in sub.axes[0].collections)
    plt.close(fig)
