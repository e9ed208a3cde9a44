"""``dpexp report sweep`` on synthetic ``metrics.csv`` files whose answer is known: categorical axes (the
law, the ship) as means with 95 % Student-t intervals over seeds, a batched grid's numeric key as lines
with interval bands (never its internal ``point`` column), heat maps on one colour scale, and titles that
say what was computed."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest

from dpexp.apps.report import style, sweep_plots
from dpexp.apps.report.main import main

T4 = 2.7764451051977987  # Student t, 97.5 % quantile, 4 degrees of freedom (5 seeds)
T3 = 3.182446305284263  # 3 degrees of freedom (4 seeds)
UNITS = sweep_plots.metric_units()


def _write(path: Path, rows: list[dict]) -> Path:
    path.mkdir(parents=True, exist_ok=True)
    with open(path / "metrics.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    return path


def _laws_by_ship(path: Path) -> Path:
    """controller x ship x 5 seeds; settling time = base + seed (mean base + 2, std sqrt(2.5)); the
    baseline on the semisub never settles."""
    rows = []
    for ship, extra in (("supply", 0.0), ("semisub", 40.0)):
        for law, base in (("proposed", 160.0), ("baseline", 180.0)):
            for seed in range(5):
                never = law == "baseline" and ship == "semisub"
                rows.append({"job": len(rows), "run_dir": str(len(rows)), "status": "ok", "controller": law,
                             "ship": ship, "sim.seed": seed,
                             "settling_time": "" if never else base + extra + seed,
                             "mean_abs_yaw": math.radians(0.1 * (1 + seed))})
    return _write(path, rows)


def _grid(path: Path, seeds: int = 4) -> Path:
    """A swept batched grid: job = law, point = the K2 scale's index; settling time 100 / K2 scale + seed
    (+ 20 s for the baseline)."""
    rows = []
    for job, law in enumerate(("proposed", "baseline")):
        for point, k2 in enumerate((0.5, 1.0, 2.0, 4.0)):
            for seed in range(seeds):
                rows.append({"job": job, "point": point, "run_dir": f"{job}/{point}", "status": "ok",
                             "controller": law, "grid": "k2_scale", "controller.K2_scale": k2,
                             "sim.seed": seed,
                             "settling_time": 100.0 / k2 + seed + 20.0 * job})
    return _write(path, rows)


def _figure(directory: Path, metric: str = "settling_time"):
    table = sweep_plots.read_table(directory)
    ok = table[table["status"] == "ok"]
    gains, text, seeds = sweep_plots.axes_of(table, UNITS)
    fig = sweep_plots.build_metric(ok, metric, UNITS, gains, text, seeds, len(table) - len(ok))
    return style.pyplot(), fig


def _title(fig) -> str:
    return fig._suptitle.get_text().replace("\n", " ")


def test_laws_side_by_side_with_t_intervals(tmp_path: Path) -> None:
    d = _laws_by_ship(tmp_path / "s")
    assert sweep_plots.axes_of(sweep_plots.read_table(d), UNITS) == ([], ["controller", "ship"], ["sim.seed"])
    plt, fig = _figure(d)
    ax = fig.axes[0]
    means, halves = [], []
    for bar in ax.containers:  # one errorbar per (law, ship) with a mean, law by law
        (x,), (y,) = bar.lines[0].get_data()
        (lo, hi), = [seg[:, 1] for seg in bar.lines[2][0].get_segments()]
        means.append(y)
        halves.append((hi - lo) / 2)
    assert means == pytest.approx([162.0, 202.0, 182.0])  # proposed supply, semisub; baseline supply
    assert halves == pytest.approx([T4 * math.sqrt(2.5) / math.sqrt(5)] * 3)
    assert [t.get_text() for t in ax.get_xticklabels()] == ["supply", "semisub"]
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["proposed", "baseline"]
    assert any(t.get_text() == "never settled" for t in ax.texts)
    title = _title(fig)
    assert "mean over 5 seeds (sim.seed), 95 % CI (Student t)" in title
    assert "5 of 20 runs never settled" in title and "_" not in title
    plt.close(fig)


def test_a_grid_plots_against_its_key_never_the_point_column(tmp_path: Path) -> None:
    d = _grid(tmp_path / "g")
    assert sweep_plots.axes_of(sweep_plots.read_table(d), UNITS) == (["controller.K2_scale"], ["controller"],
                                                                     ["sim.seed"])
    plt, fig = _figure(d)
    ax = fig.axes[0]
    lines = [ln for ln in ax.get_lines() if ln.get_label() in ("law proposed", "law baseline")]
    half = T3 * np.std([0, 1, 2, 3], ddof=1) / 2.0
    for line, offset in zip(lines, (0.0, 20.0), strict=True):
        assert line.get_xdata() == pytest.approx([0.5, 1.0, 2.0, 4.0])
        assert line.get_ydata() == pytest.approx(100.0 / np.array([0.5, 1, 2, 4]) + 1.5 + offset)
    for band, offset in zip(ax.collections, (0.0, 20.0), strict=True):  # the 95 % bands
        y = band.get_paths()[0].vertices[:, 1]
        mean = 100.0 / 4.0 + 1.5 + offset
        assert y.min() == pytest.approx(mean - half) and y.max() == pytest.approx(200.0 + 1.5 + offset + half)
    assert ax.get_xlabel() == "$K_2$ scale"
    assert "point" not in _title(fig) and "mean over 4 seeds (sim.seed), 95 % CI (Student t)" in _title(fig)
    plt.close(fig)


def test_one_run_per_point_has_no_interval(tmp_path: Path) -> None:
    plt, fig = _figure(_grid(tmp_path / "g", seeds=1))
    assert not fig.axes[0].collections
    assert "one run per point, no interval" in _title(fig)
    plt.close(fig)


def test_heat_maps_share_one_colour_scale(tmp_path: Path) -> None:
    rows = [{"job": i, "run_dir": str(i), "status": "ok", "controller": law, "controller.K1_scale": k1,
             "controller.K2_scale": k2, "sim.seed": seed, "settling_time": 100.0 / (k1 * k2) + seed + off}
            for i, (law, off, k1, k2, seed) in enumerate(
                (law, off, k1, k2, seed) for law, off in (("proposed", 0.0), ("baseline", 50.0))
                for k1 in (1.0, 2.0) for k2 in (1.0, 2.0) for seed in (0, 1))]
    plt, fig = _figure(_write(tmp_path / "h", rows))
    heat = [ax for ax in fig.axes if ax.get_title()]
    assert [ax.get_title() for ax in heat] == ["law proposed", "law baseline"]
    for ax in heat:
        assert ax.collections[0].get_clim() == pytest.approx((25.5, 150.5))
    assert sorted(float(t.get_text()) for t in heat[0].texts) == [25.5, 50.5, 50.5, 100.5]
    assert "cells: mean over 2 seeds (sim.seed)" in _title(fig)
    plt.close(fig)


def test_a_seed_sweep_alone_is_one_group(tmp_path: Path) -> None:
    rows = [{"job": s, "run_dir": str(s), "status": "ok", "sim.seed": s, "settling_time": 10.0 * s}
            for s in range(4)]
    plt, fig = _figure(_write(tmp_path / "seeds", rows))
    (bar,) = fig.axes[0].containers
    assert bar.lines[0].get_ydata()[0] == pytest.approx(15.0)
    assert [t.get_text() for t in fig.axes[0].get_xticklabels()] == ["all runs"]
    plt.close(fig)


def test_the_command_writes_png_and_pdf_per_metric(tmp_path: Path) -> None:
    d = _laws_by_ship(tmp_path / "s")
    assert main(["sweep", str(d)]) == 0
    for m in ("settling_time", "mean_abs_yaw"):
        assert all((d / "plots" / f"{m}.{ext}").stat().st_size > 1000 for ext in ("png", "pdf"))
