"""Tests of ``dpexp report``: runs and reuse, Table 1 from run files, figures, sweep plots, bad input."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import h5py
import numpy as np
import pytest

from dpexp.apps.report import cases, figures, sweep_plots, table1
from dpexp.apps.report.main import main, run_report
from tests.report_helpers import DURATION, assert_second_call_reuses, copy_report

# on one pytest-xdist worker: the session's short report (conftest.report_dir) is made once
pytestmark = pytest.mark.xdist_group("report")


def _csv(path: Path) -> dict[tuple[str, str, str], dict[str, str]]:
    with open(path, newline="") as fh:
        return {(r["table"], r["index"], r["case"]): r for r in csv.DictReader(fh)}


def test_writes_every_file(report_dir: Path) -> None:
    names = ["table1.csv", "table1.md", "table1.tex", "report.md", "fig1.png", "fig1.pdf", "fig2.png",
             "fig2.pdf", *[f"fig{n}_{p}.{e}" for n in (1, 2) for p in "ABCDE" for e in ("png", "pdf")]]
    for name in names:
        assert (report_dir / name).stat().st_size > 1000 or name.startswith("table1"), name
    for case in cases.CASES:
        assert (report_dir / case.key / "run.h5").is_file()
        assert (report_dir / case.key / "metrics.json").is_file()
    text = (report_dir / "report.md").read_text()
    for needle in ("Horizon: 60 s", "Wave model", "M (kg, kg m, kg m^2)", "velocity source", "convention",
                   "## Notes", "158.1 s", "table1.tex"):
        assert needle in text, needle


def test_table_has_paper_values_and_differences(report_dir: Path) -> None:
    rows = _csv(report_dir / "table1.csv")
    cell = rows[("table1", "mean_abs_north", "proposed_example1")]
    assert float(cell["paper"]) == pytest.approx(0.5790)
    assert float(cell["difference"]) == pytest.approx(float(cell["ours"]) - 0.5790)
    # 60 s is too short to settle: a difference in kind, marked and explained
    settle = rows[("table1", "settling_time", "proposed_example1")]
    assert settle["ours"] == "" and settle["flag"] == "kind"
    assert rows[("table1", "settling_time", "baseline_example2")]["paper"] == "never"
    md = (report_dir / "table1.md").read_text()
    assert "never†" in md and "tau_com, Ex. 2" in md and "‖theta_1‖" in md
    assert "||" not in md  # a pipe in a label would break the Markdown table
    yaw = float(rows[("table1", "mean_abs_yaw", "proposed_example1")]["ours"])
    from dpexp import load_run

    rad = load_run(report_dir / "proposed_example1").metrics["mean_abs_yaw"]
    assert yaw == pytest.approx(math.degrees(rad))  # degrees in the table, radians in the file
    tex = (report_dir / "table1.tex").read_text()
    assert tex.count(r"\\") >= 25 and r"\begin{tabular}" in tex and "‖" not in tex


def test_table_is_computed_from_the_run_files(report_dir: Path, tmp_path: Path) -> None:
    out = copy_report(report_dir, tmp_path)
    with h5py.File(out / "proposed_example1" / "run.h5", "r+") as f:
        f["metrics"].attrs["settling_time"] = 123.0
        f["metrics"].attrs["mean_abs_north"] = 99.0
    with h5py.File(out / "baseline_example2" / "run.h5", "r+") as f:
        f["metrics"].attrs["theta_norm"] = 4321.0
    run_report(out, DURATION, 1, progress=False)
    rows = _csv(out / "table1.csv")
    settle = rows[("table1", "settling_time", "proposed_example1")]
    assert float(settle["ours"]) == 123.0 and float(settle["difference"]) == pytest.approx(33.0)
    assert settle["flag"] == ""  # was "kind" (never settled) before the edit
    assert float(rows[("table1", "mean_abs_north", "proposed_example1")]["ours"]) == 99.0
    assert float(rows[("weights", "theta_norm", "baseline_example2")]["ours"]) == 4321.0
    # the edited attribute no longer matches the logged signal: the report says so
    assert "WARNING: the /metrics attributes disagree" in (out / "report.md").read_text()


def test_second_call_reuses_the_runs(report_dir: Path, tmp_path: Path) -> None:
    assert_second_call_reuses(copy_report(report_dir, tmp_path), cases.CASES, 4)


def test_a_changed_config_is_rerun(report_dir: Path, tmp_path: Path) -> None:
    out = copy_report(report_dir, tmp_path)
    with h5py.File(out / "baseline_example1" / "run.h5", "r+") as f:
        f.attrs["config"] = str(f.attrs["config"]).replace("K1:", "K1_old:")
    ran: list = []
    _, todo = cases.ensure_runs(out, DURATION, 1, progress=False, run=ran.append)
    assert [j.case.key for j in ran] == ["baseline_example1"] == [j.case.key for j in todo]


def test_figures_have_every_panel_with_data_and_units(report_dir: Path) -> None:
    from dpexp import load_run

    runs = {law: load_run(report_dir / f"{law}_example1") for law in ("proposed", "baseline")}
    fig = figures.build_figure(runs, ["info"])
    subfigs = [sub for row in fig.subfigs for sub in row.subfigs]  # three rows of two
    assert len(fig.subfigs) == 3 and len(subfigs) == 6
    for key, sub in zip(figures.PANELS, subfigs, strict=False):
        assert sub._suptitle.get_text().startswith(key)
        axes = sub.axes
        assert len(axes) == (6 if key == "E" else 3), key  # E: whole run and after the transient
        for ax in axes:
            assert "(" in ax.get_ylabel() and ax.get_ylabel().endswith(")"), ax.get_ylabel()
            data = [ln for ln in ax.get_lines() if ln.get_linestyle() in ("-", "--")]
            assert {ln.get_linestyle() for ln in data} >= {"-", "--"}, key
            assert all(np.isfinite(ln.get_ydata()).any() for ln in data)
        assert axes[-1].get_xlabel() == "time $t$ (s)"
        assert not sub.legends  # the composite's one legend is in the information box
    (legend,) = subfigs[5].legends
    assert {t.get_text() for t in legend.get_texts()} >= {"settling band (Table 1)",
                                                          r"proposed $\tau$ (eqs. 10-26)"}
    import matplotlib.pyplot as plt

    plt.close(fig)


def test_seeds_are_the_monte_carlo_part(report_dir: Path, tmp_path: Path) -> None:
    """report.seeds runs the paper's four cases over more seeds for table1_mc; Table 1 stays seed 0."""
    out = copy_report(report_dir, tmp_path)
    assert main([f"report.out={out}", f"report.duration={DURATION:g}", "report.seeds=2"]) == 0
    assert (out / "proposed_example1" / "seed_1" / "run.h5").is_file()
    assert not (out / "pid_example1" / "seed_1").exists()
    cell = _csv(out / "table1.csv")[("table1", "mean_abs_north", "proposed_example1")]
    assert cell["n_runs"] == "1" and cell["ours_std"] == ""
    assert "±" in (out / "table1_mc.md").read_text()
    assert "This call ran 4 of 25 runs" in (out / "report.md").read_text()


def test_aggregate_and_flags() -> None:
    assert table1.aggregate([1.0, 3.0]) == (2.0, pytest.approx(math.sqrt(2.0)), 2, 0)
    mean, std, n, n_nan = table1.aggregate([math.nan, 4.0])
    assert (mean, n, n_nan) == (4.0, 2, 1) and math.isnan(std)
    base = {"settling_time": 100.0, "mean_abs_north": 0.58, "mean_abs_east": 0.28, "mean_abs_yaw": 0.0036}
    metrics = {c.key: [dict(base)] for c in cases.CASES}
    statuses = {c.key: ["ok"] for c in cases.CASES}
    statuses["proposed_example2"] = ["diverged"]
    cells = table1.compute(metrics, statuses)["table1"]
    assert cells["settling_time"]["baseline_example2"].flag == "kind"  # settles here, never in the paper
    assert cells["settling_time"]["proposed_example1"].flag == ""  # 100 vs 90 s
    assert cells["mean_abs_north"]["proposed_example2"].flag == "status"
    assert cells["mean_abs_yaw"]["proposed_example1"].mean == pytest.approx(math.degrees(0.0036))


def _sweep_csv(path: Path, two_d: bool) -> Path:
    path.mkdir(parents=True, exist_ok=True)
    rows, job = [], 0
    for k1 in (0.006, 0.012, 0.024):
        for k2 in ((1e6, 2e6) if two_d else (2e6,)):
            for seed in (0, 1):
                settle = "" if k1 == 0.006 else str(1.9 / k1 + seed)
                rows.append({"job": job, "run_dir": str(job), "status": "ok",
                             "controller.K1": f"[{k1},{k1},{k1}]", "controller.K2": f"[{k2},{k2},{k2 * 1e3}]",
                             "sim.seed": str(seed), "settling_time": settle, "mean_abs_north": str(0.02 / k1),
                             "mean_abs_yaw": "0.001", "theta_norm": "100.0"})
                job += 1
    rows[-1]["status"] = "diverged"
    with open(path / "metrics.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    return path


def test_sweep_plots_1d_and_2d(tmp_path: Path) -> None:
    one = _sweep_csv(tmp_path / "one", two_d=False)
    assert main(["sweep", str(one)]) == 0
    for m in ("settling_time", "mean_abs_north", "mean_abs_yaw", "theta_norm"):
        assert (one / "plots" / f"{m}.png").stat().st_size > 1000
    table = sweep_plots.read_table(one)
    assert sweep_plots.axes_of(table, sweep_plots.metric_units()) == (["controller.K1"], [], ["sim.seed"])
    two = _sweep_csv(tmp_path / "two", two_d=True)
    assert main(["sweep", str(two), "--metric", "settling_time", "--out", str(tmp_path / "p")]) == 0
    assert all((tmp_path / "p" / f"settling_time.{ext}").is_file() for ext in ("png", "pdf"))
    gains, _, _ = sweep_plots.axes_of(sweep_plots.read_table(two), sweep_plots.metric_units())
    assert gains == ["controller.K1", "controller.K2"]
    assert sweep_plots.number("[4e6,4e6,4e9]") == 4e6 and sweep_plots.number("3") == 3.0
    assert sweep_plots.number("baseline") is None


@pytest.mark.parametrize("args", [
    ["report.seeds=0"], ["report.seeds=two"], ["report.duration=-5"], ["report.duration=abc"],
    ["report.colour=red"], ["seeds=3"], ["sweep"], ["sweep", "/no/such/dir"], ["sweep", ".", "--bogus", "x"],
])
def test_bad_arguments_exit_2_with_one_line(args: list[str], capsys, tmp_path: Path) -> None:
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("dpexp report: error:")


def test_sweep_bad_metric_and_no_csv(tmp_path: Path, capsys) -> None:
    d = _sweep_csv(tmp_path / "s", two_d=False)
    assert main(["sweep", str(d), "--metric", "nope"]) == 2
    assert main(["sweep", str(tmp_path)]) == 2
    err = capsys.readouterr().err.splitlines()
    assert "nope" in err[0] and "no metrics.csv" in err[1]


@pytest.mark.slow
def test_full_horizon_report_states_the_known_differences(tmp_path: Path) -> None:
    """The paper's horizon-length report: Ex. 1 cannot settle before the K1 bound (README, "Known facts
    about the paper")."""
    run_report(tmp_path, cases.DEFAULT_DURATION, 1, progress=False)
    rows = _csv(tmp_path / "table1.csv")
    from dpexp.apps.report.cases import kinematic_bound
    from dpexp.io.store import load_run

    bound, _ = kinematic_bound(load_run(tmp_path / "proposed_example1").config)
    assert bound == pytest.approx(math.log(20 / 3) / 0.012)
    for key in ("proposed_example1", "baseline_example1"):
        assert float(rows[("table1", "settling_time", key)]["ours"]) >= bound
    text = (tmp_path / "report.md").read_text()
    assert "Horizon: 1000 s (the default)" in text and "leakage time constants" in text
