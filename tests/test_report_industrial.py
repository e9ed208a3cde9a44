"""Tests of the report's industrial-loop comparison: 12 cases run or reused, the comparison table from the
run files, the observer figure."""

from __future__ import annotations

import math
from pathlib import Path

import h5py
import numpy as np
import pytest
from omegaconf import OmegaConf

from dpexp import load_run
from dpexp.apps.report import cases, industrial
from dpexp.apps.report.main import run_report
from dpexp.apps.report.observer_figure import build_observer_figure, rotate_to_earth
from tests.report_helpers import DURATION, assert_second_call_reuses, copy_report, drawn_figure, rows_by_case

# on one pytest-xdist worker: the session's short report (conftest.report_dir) is made once
pytestmark = pytest.mark.xdist_group("report")


def test_every_case_is_present_once(report_dir: Path) -> None:
    keys = [c.key for c in industrial.COMPARISON]
    assert len(keys) == len(set(keys)) == 12
    assert {c.key for c in cases.CASES} <= set(keys)  # the paper's four are Table 1's runs
    assert {p.name for p in report_dir.iterdir() if p.is_dir()} >= set(keys)  # and the thruster cases
    rows = rows_by_case(report_dir / "comparison.csv")
    assert list(rows) == keys
    for case in industrial.COMPARISON:
        row, cfg = rows[case.key], OmegaConf.create(load_run(report_dir / case.key).config)
        observer = row["feed"] == "observer"
        assert cfg.observer.name == ("passive" if observer else "none")
        assert (cfg.controller.position, cfg.controller.velocity) == (
            ("observer", "observer") if observer else ("filtered", True))
        assert cfg.controller.name == case.law and row["status"] == "ok"
        assert row["settling_time (s)"] == "never"  # 60 s is too short to settle
        assert (row["obs_rms_x (mm)"] != "") == observer
        assert float(row["control_energy_surge (N² s)"]) > 0
    md = (report_dir / "comparison.md").read_text()
    assert md.count("\n| ") == 13 and "never" in md and "PID" in md and "||" not in md
    text = (report_dir / "report.md").read_text()
    assert "## Industrial loop" in text and "observer rms error x / y / ψ" in text
    assert "PID, Ex. 2, paper's signals → observer" in text and "The laws on the observer, Ex. 1" in text
    assert "This call ran 21 of 21 runs" in text


def test_comparison_is_computed_from_the_run_files(report_dir: Path, tmp_path: Path) -> None:
    out = copy_report(report_dir, tmp_path)
    key = industrial.FIGURE_CASE
    with h5py.File(out / key / "run.h5", "r+") as f:
        f["metrics"].attrs["settling_time"] = 42.0
        f["metrics"].attrs["control_energy_surge"] = 1.5e12
        f["observer/eta_hat"][:, 0] = f["eta"][:, 0] + 0.25  # a 0.25 m error in x
    with h5py.File(out / "baseline_example2" / "run.h5", "r+") as f:
        f["metrics"].attrs["mean_abs_east"] = 7.5
    run_report(out, DURATION, 1, progress=False)
    rows = rows_by_case(out / "comparison.csv")
    assert float(rows[key]["settling_time (s)"]) == 42.0
    assert float(rows[key]["control_energy_surge (N² s)"]) == 1.5e12
    assert float(rows[key]["obs_rms_x (mm)"]) == pytest.approx(250.0)
    assert float(rows["baseline_example2"]["mean_abs_east (m)"]) == 7.5
    assert "| 42.0 |" in (out / "comparison.md").read_text()


def test_second_call_reuses_every_run(report_dir: Path, tmp_path: Path) -> None:
    out = copy_report(report_dir, tmp_path)
    assert_second_call_reuses(out, industrial.ALL_CASES, 12, checked=industrial.COMPARISON)


def test_observer_figure_has_its_panels_with_data_and_units(report_dir: Path) -> None:
    import matplotlib.pyplot as plt

    run, fig = drawn_figure(report_dir, "fig_observer", industrial.FIGURE_CASE, build_observer_figure)
    axes = np.array(fig.axes).reshape(3, 5)
    for ax in axes.ravel():
        assert ax.get_ylabel().endswith(")") and "(" in ax.get_ylabel()
        assert all(np.isfinite(ln.get_ydata()).all() for ln in ax.get_lines())
        assert len(ax.get_lines()) >= 2
    assert [ax.get_xlabel() for ax in axes[-1]] == ["time $t$ (s)"] * 5
    assert [axes[i, 0].get_ylabel() for i in range(3)] == ["$x$ (m)", "$y$ (m)", r"$\psi$ (deg)"]
    assert [axes[i, 2].get_ylabel() for i in range(3)] == ["$u$ (m/s)", "$v$ (m/s)", "$r$ (deg/s)"]
    assert [axes[i, 4].get_ylabel() for i in range(3)] == ["$b_N$ (kN)", "$b_E$ (kN)", r"$b_\psi$ (kN m)"]
    labels = {ln.get_label() for ln in axes[0, 0].get_lines()}
    assert {"measurement (raw)", "true (low-frequency)", "observer estimate"} <= labels
    hat = [ln for ln in axes[0, 4].get_lines() if ln.get_label() == r"observer $\hat b$"][0]
    assert np.allclose(hat.get_ydata(), run["observer/b_hat"][:, 0] / 1e3)
    (legend,) = fig.legends  # one, below the figure
    assert {"measurement (raw)", r"observer $\hat b$"} <= {t.get_text() for t in legend.get_texts()}
    plt.close(fig)


def test_settled_by_names_the_last_axis_to_enter_its_band() -> None:
    from dpexp.apps.report.figures import settled_by

    t = np.arange(0.0, 10.0, 1.0)
    eta = np.zeros((10, 3))
    eta[:3, 0], eta[:6, 1], eta[4, 1] = 10.0, 5.0, 1.0  # y enters at 4 s, leaves again, stays in from 6 s
    config = OmegaConf.to_yaml({"sim": {"eta_d": [0.0, 0.0, 0.0], "settle_band": [3.0, 3.0, 1.0]}})
    run = type("R", (), {"signals": {"time": t, "eta": eta}, "config": config})()
    assert settled_by(run) == ("east", 5.0, 5.0)
    eta[-1, 2] = math.radians(2.0)  # outside at the end: never settles
    assert settled_by(run)[0] == ""


def test_rotate_to_earth_and_observer_errors() -> None:
    body = np.array([[1.0, 0.0, 5.0], [0.0, 2.0, 0.0]])
    earth = rotate_to_earth(body, np.array([math.pi / 2, 0.0]))
    assert np.allclose(earth, [[0.0, 1.0, 5.0], [0.0, 2.0, 0.0]])
    t = np.linspace(0.0, 10.0, 11)
    eta, nu = np.zeros((11, 3)), np.zeros((11, 3))
    hat = eta.copy()
    hat[:, 2] = 2 * math.pi + 0.01  # a heading error of 0.01 rad, wrapped
    hat[:5, 0] = 100.0  # the first half does not count
    run = type("R", (), {"signals": {"time": t, "eta": eta, "nu": nu, "observer/eta_hat": hat,
                                     "observer/nu_hat": nu + 0.1}})()
    err = industrial.observer_errors(run)
    assert err["obs_rms_x"] == 0.0 and err["obs_rms_psi"] == pytest.approx(0.01)
    assert err["obs_rms_u"] == pytest.approx(0.1)
    run.signals = {"time": t, "eta": eta, "nu": nu}
    assert all(math.isnan(v) for v in industrial.observer_errors(run).values())
