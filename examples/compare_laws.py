"""A worked example: the proposed law of Hu, Du & Krstic (2019) against the baseline of Du et al., over a
few seeds, from a config to a journal-ready figure.

    python examples/compare_laws.py                      # 3 seeds x 2 laws x 400 s into runs/example
    python examples/compare_laws.py --duration 60 --seeds 2 --out /tmp/example   # a quick look

Steps: (1) compose a config with the Python API, exactly as ``dpexp run`` would; (2) simulate it in memory
and write each run to its own ``run.h5``; (3) read the run files back with ``dpexp.load_run`` into pandas
tables: one row per run of its metrics, and the time series of every run; (4) compare the laws: mean,
standard deviation and 95 % Student-t interval over the seeds, and the paired difference seed by seed
(the same seed draws the same noise and waves for both laws); (5) plot with pandas in dpexp's journal
style; (6) optionally, the same series as an xarray DataArray (if xarray is installed).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

import dpexp
from dpexp.apps.report import style
from dpexp.io.store import write_run

LAWS = ("proposed", "baseline")
METRICS = ("settling_time", "mean_abs_north")  # s (NaN: never settled); m, over the whole run


def simulate_all(out: Path, duration: float, seeds: int) -> list[Path]:
    """Steps 1-2: one run per law and seed, each written to ``out/<law>/seed_<k>/run.h5``."""
    paths = []
    for law in LAWS:
        for seed in range(seeds):
            # any `dpexp run` override works here: groups (ship=, sea=), keys (controller.K1_scale=2)
            cfg = dpexp.compose(["experiment=example1", f"controller={law}", f"sim.seed={seed}",
                                 f"sim.duration={duration:g}"])
            result = dpexp.simulate(cfg)  # in memory: result["eta"], result.metrics, result.status
            paths.append(write_run(out / law / f"seed_{seed}" / "run.h5", result))
            print(f"{law} seed {seed}: {result.status}, settling {result.metrics['settling_time']:.1f} s")
    return paths


def metrics_table(paths: list[Path]) -> pd.DataFrame:
    """Step 3a: one row per run file: law, seed, status and every metric (SI; NaN = never settled)."""
    rows = []
    for path in paths:
        run = dpexp.load_run(path)
        law = path.parent.parent.name  # or read it from the stored config: run.config
        rows.append({"law": law, "seed": run.seed, "status": run.status, **run.metrics})
    return pd.DataFrame(rows)


def series_table(paths: list[Path]) -> pd.DataFrame:
    """Step 3b: the time series of every run in long form (law, seed, time); distance to the set-point in
    m, heading error in deg, surge force in kN."""
    frames = []
    for path in paths:
        run = dpexp.load_run(path)
        eta, tau = run["eta"], run["tau"]  # (N, 3): x, y (m), psi (rad); N, N, N m
        frames.append(pd.DataFrame({
            "law": path.parent.parent.name, "seed": run.seed, "time": run["time"],
            "distance": np.hypot(eta[:, 0], eta[:, 1]), "heading": np.degrees(eta[:, 2]),
            "tau_surge": tau[:, 0] * 1e-3}))
    return pd.concat(frames, ignore_index=True)


def t_interval(values: pd.Series, level: float = 0.95) -> pd.Series:
    """Mean, sample std, n and the Student-t interval of the mean of the finite values."""
    v = values.dropna()
    half = np.nan
    if v.size > 1:  # the t quantile with n - 1 degrees of freedom times the standard error
        half = stats.t.ppf(0.5 + level / 2, v.size - 1) * v.std(ddof=1) / np.sqrt(v.size)
    return pd.Series({"mean": v.mean(), "std": v.std(ddof=1), "n": v.size, "ci_low": v.mean() - half,
                      "ci_high": v.mean() + half})


def compare(table: pd.DataFrame, metric: str) -> pd.DataFrame:
    """Step 4: per law the t-interval of ``metric``, and the paired difference proposed - baseline."""
    per_law = table.groupby("law")[metric].apply(t_interval).unstack()
    wide = table.pivot(index="seed", columns="law", values=metric)
    per_law.loc["proposed - baseline"] = t_interval(wide["proposed"] - wide["baseline"])
    return per_law


def plot(series: pd.DataFrame, table: pd.DataFrame, out: Path) -> list[Path]:
    """Step 5: the distance to the set-point, mean over seeds with its spread, and the settling times."""
    plt = style.pyplot()
    with style.journal():  # TrueType fonts, 7-8 pt type, 300 dpi: what the report's figures use
        fig, (ax, bx) = plt.subplots(1, 2, figsize=style.figsize(2, 2.4), layout="constrained",
                                     width_ratios=(2.5, 1))
        for i, (law, frame) in enumerate(series.groupby("law", sort=False)):
            by_time = frame.groupby("time")["distance"]
            mean, low, high = by_time.mean(), by_time.min(), by_time.max()
            mean.plot(ax=ax, color=f"C{i}", label=f"{law}: mean over seeds")
            ax.fill_between(mean.index, low, high, color=f"C{i}", alpha=0.25, lw=0, label=f"{law}: min-max")
        ax.set(xlabel="time $t$ (s)", ylabel=r"distance $\sqrt{x^2 + y^2}$ (m)")
        ax.legend()
        table.boxplot(column="settling_time", by="law", ax=bx, grid=False)
        bx.set(title="", xlabel="law", ylabel="settling time (s)")
        fig.suptitle(f"Example 1, {table['seed'].nunique()} seeds per law")
        files = style.save(fig, out, "compare_laws")
        plt.close(fig)
    return files


def as_xarray(series: pd.DataFrame):
    """Step 6 (optional): the distance as an xarray DataArray over (law, seed, time), or None."""
    try:
        import xarray  # noqa: F401 - only to see whether it is installed
    except ImportError:
        return None
    return series.set_index(["law", "seed", "time"])["distance"].to_xarray()


def main(argv: list[str] | None = None) -> pd.DataFrame:
    """Run the example; returns the comparison (:func:`compare`) of each of :data:`METRICS`."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=400.0, help="s per run (default 400)")
    parser.add_argument("--seeds", type=int, default=3, help="seeds per law (default 3)")
    parser.add_argument("--out", type=Path, default=Path("runs") / "example", help="output directory")
    args = parser.parse_args(argv)
    paths = simulate_all(args.out, args.duration, args.seeds)
    table = metrics_table(paths)
    table.to_csv(args.out / "metrics.csv", index=False)
    result = pd.concat({m: compare(table, m) for m in METRICS}, names=["metric", "law"])
    result.to_csv(args.out / "comparison.csv")
    print(result.to_string(float_format=lambda v: f"{v:.2f}"))
    series = series_table(paths)
    print("figure:", *plot(series, table, args.out))
    da = as_xarray(series)
    if da is not None:
        print("xarray: final distance, mean over seeds (m):",
              da.isel(time=-1).mean("seed").round(3).to_series().to_dict())
    return result


if __name__ == "__main__":
    main()
