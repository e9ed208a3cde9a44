"""Tests of the report's thruster comparison: the thruster cases run or reused with their overrides, the
table from the run files, the thruster figure."""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np
import pytest
from omegaconf import OmegaConf

from dpexp import load_run
from dpexp.apps.report import industrial, thrusters
from dpexp.apps.report.main import run_report
from dpexp.apps.report.thruster_figure import WINDOW, build_thruster_figure, saturated_spans, thruster_names
from tests.report_helpers import DURATION, assert_second_call_reuses, copy_report, drawn_figure, rows_by_case

# on one pytest-xdist worker: the session's short report (conftest.report_dir) is made once
pytestmark = pytest.mark.xdist_group("report")


def test_every_thruster_case_is_present_with_its_overrides(report_dir: Path) -> None:
    keys = [c.key for c in thrusters.CASES]
    assert len(keys) == len(set(keys)) == 9 and not set(keys) & {c.key for c in industrial.ALL_CASES}
    assert {(c.law, c.example, thrusters.scale_of(c)) for c in thrusters.CASES} == {
        *((law, ex, 1.0) for law in ("proposed", "baseline", "pid") for ex in (1, 2)),
        *((law, 1, thrusters.WEAK_SCALE) for law in ("proposed", "baseline", "pid"))}
    rows = rows_by_case(report_dir / "thrusters.csv")
    assert list(rows) == keys
    for case in thrusters.CASES:
        run, row = load_run(report_dir / case.key), rows[case.key]
        cfg = OmegaConf.create(run.config)
        assert {"actuators=thrusters", "actuators.allocation=qp", f"controller={case.law}",
                f"experiment=example{case.example}", f"sim.duration={DURATION}"} <= set(run.overrides)
        weak = thrusters.scale_of(case) != 1.0
        assert (f"actuators.thrust_scale={thrusters.WEAK_SCALE:g}" in run.overrides) == weak
        assert cfg.actuators.name == "thrusters" and cfg.actuators.allocation == "qp"
        assert cfg.actuators.thrust_scale == pytest.approx(thrusters.scale_of(case))
        pid = case.law == "pid"
        assert cfg.observer.name == ("passive" if pid else "none") and row["feed"] == (
            "observer" if pid else "paper")
        assert (cfg.controller.position, cfg.controller.velocity) == (
            ("observer", "observer") if pid else ("filtered", True))
        assert thrusters.ideal(case).feed == (industrial.OBSERVER_FEED if pid else ())
        assert row["status"] == "ok" and row["settling_time (s)"] == "never"
        assert row["ideal_settling_time (s)"] == "never"  # 60 s is too short to settle
        assert float(row["mean_power (kW)"]) > 0 and float(row["peak_power (MW)"]) > 0
        assert (float(row["saturation_fraction (% of run)"]) > 0) == (weak or (pid and case.example == 2))
    md = (report_dir / "thrusters.md").read_text()
    assert md.count("\n| ") == 10 and "never" in md and "||" not in md
    text = (report_dir / "report.md").read_text()
    assert "## Thrusters: do the laws settle" in text and "Weak vessel (actuators.thrust_scale=0.3" in text
    assert "fig_thrusters.png" in text and "This call ran 21 of 21 runs" in text


def test_thruster_table_is_computed_from_the_run_files(report_dir: Path, tmp_path: Path) -> None:
    out = copy_report(report_dir, tmp_path)
    key = thrusters.FIGURE_CASE
    with h5py.File(out / key / "run.h5", "r+") as f:
        f["metrics"].attrs["saturation_fraction"] = 0.125
        f["metrics"].attrs["peak_power"] = 7.5e6
        f["metrics"].attrs["allocation_error_sway"] = 2.5e6
        f["metrics"].attrs["settling_time"] = 42.0
    with h5py.File(out / "pid_observer_example1" / "run.h5", "r+") as f:  # the PID's ideal-actuator run
        f["metrics"].attrs["settling_time"] = 33.0
    run_report(out, DURATION, 1, progress=False)
    rows = rows_by_case(out / "thrusters.csv")
    assert float(rows[key]["saturation_fraction (% of run)"]) == pytest.approx(12.5)
    assert float(rows[key]["peak_power (MW)"]) == pytest.approx(7.5)
    assert float(rows[key]["allocation_error_sway (kN s)"]) == pytest.approx(2500.0)
    assert float(rows[key]["settling_time (s)"]) == 42.0
    weak_pid = f"pid_observer_thrusters_scale{thrusters.WEAK_SCALE:g}_example1"
    for pid in ("pid_observer_thrusters_example1", weak_pid):
        assert float(rows[pid]["ideal_settling_time (s)"]) == 33.0
    assert rows["pid_observer_thrusters_example2"]["ideal_settling_time (s)"] == "never"
    md = (out / "thrusters.md").read_text()
    assert "| 42.0 |" in md and "| 12.50 |" in md and "| 7.50 |" in md and "| 33.0 |" in md


def test_second_call_reuses_every_run(report_dir: Path, tmp_path: Path) -> None:
    assert_second_call_reuses(copy_report(report_dir, tmp_path), thrusters.ALL_CASES, 21)


def _visible(fig) -> list:
    return [ax for ax in fig.axes if ax.get_visible()]


def test_thruster_figure_has_its_panels_with_data_and_units(report_dir: Path) -> None:
    import matplotlib.pyplot as plt

    run, fig = drawn_figure(report_dir, "fig_thrusters", thrusters.FIGURE_CASE, build_thruster_figure)
    axes = np.array(fig.axes).reshape(3, 4)
    assert len(_visible(fig)) == 12
    t = run["time"]
    for ax in axes.ravel():
        assert ax.get_ylabel().endswith(")") and "(" in ax.get_ylabel()
        assert all(np.isfinite(ln.get_ydata()).all() and len(ln.get_ydata()) for ln in ax.get_lines())
    assert [ax.get_xlabel() for ax in axes[-1]] == ["time $t$ (s)"] * 4
    assert [axes[i, 0].get_ylabel() for i in range(3)] == [
        r"surge $\tau_1$, $u_1$ (kN)", r"sway $\tau_2$, $u_2$ (kN)", r"yaw $\tau_3$, $u_3$ (kN m)"]
    for i, scale in enumerate((1e-3, 1e-3, 1e-3)):
        tau, applied = axes[i, 0].get_lines()[:2]
        assert np.allclose(tau.get_ydata(), run["tau"][t <= WINDOW, i] * scale)
        assert np.allclose(applied.get_ydata(), run["actuators/tau_applied"][t <= WINDOW, i] * scale)
        assert len(axes[i, 1].get_lines()[0].get_ydata()) == int((t >= WINDOW).sum())
    tmax = run["actuators/thrust_max"] / 1e3
    for k in range(6):
        ax = axes[k % 3, 2 + k // 3]
        assert ax.get_ylabel() == f"$T_{{{k + 1}}}$ (kN)"
        thrust, *limits = ax.get_lines()
        assert np.allclose(thrust.get_ydata(), run["actuators/thrust"][t <= WINDOW, k] / 1e3)
        assert sorted(float(ln.get_ydata()[0]) for ln in limits) == pytest.approx([-tmax[k], tmax[k]])
        assert ax.patches  # the weak vessel saturates in its first seconds: shaded
    (legend,) = fig.legends  # one, below the figure, for the force and the thrust columns
    assert {"thrust $T_i$", r"commanded $\tau$ (law)"} <= {t.get_text() for t in legend.get_texts()}
    plt.close(fig)
    fig = build_thruster_figure(load_run(report_dir / "pid_observer_thrusters_example2"), "title")
    assert len(_visible(fig)) == 6 + 8 and len(fig.axes) == 4 * 4  # eight azimuths: four rows
    plt.close(fig)


def test_spans_names_and_scales() -> None:
    t = np.arange(0.0, 5.0, 0.5)
    flag = np.array([1, 1, 0, 0, 1, 0, 0, 0, 1, 1.0])
    assert saturated_spans(t, flag) == [(-0.25, 0.75), (1.75, 2.25), (3.75, 4.75)]
    assert saturated_spans(t, np.zeros(t.size)) == []
    config = OmegaConf.to_yaml({"actuators": {"failed": [1]}, "ship": {"thrusters": [
        {"type": "tunnel", "x": 30.0, "y": 0.0}, {"type": "main", "x": -35.0, "y": 8.0},
        {"type": "main", "x": -35.0, "y": -8.0}]}})
    assert thruster_names(config) == ["T1 tunnel (30, 0) m", "T3 main (-35, -8) m"]
    weak = next(c for c in thrusters.CASES if c.key == thrusters.FIGURE_CASE)
    assert thrusters.scale_of(weak) == thrusters.WEAK_SCALE and thrusters.full_size(weak).feed[-1] == (
        "actuators.allocation=qp")
    assert thrusters.ideal(weak).key == "proposed_example1"
