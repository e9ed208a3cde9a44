"""End to end: the console script runs, writes run.h5 and metrics.json, and the file reads back."""

import json
import subprocess
import sys

import h5py
import numpy as np

from dpexp import load_run

DATASETS = ["time", "eta", "nu", "eta_measured", "controller/eta", "controller/nu", "controller/alpha1_dot",
            "controller/theta", "controller/delta_hat", "controller/rbf_centers", "controller/rbf_widths",
            "tau", "disturbance", "disturbance_parts/bias", "disturbance_parts/wind",
            "disturbance_parts/current"]


def test_cli_run_writes_a_complete_run_file(tmp_path):
    run_dir = tmp_path / "one"
    cmd = [sys.executable, "-m", "dpexp.cli", "run", "ship=supply", "sea=state3", "sim.duration=60",
           f"hydra.run.dir={run_dir}"]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert "settling_time" in out.stdout
    with h5py.File(run_dir / "run.h5") as f:
        for name in DATASETS:
            assert name in f, name
            assert f[name].attrs.get("units") or len(f[name].attrs["component_units"]), name
        for key in ("schema_version", "dpexp_version", "config", "overrides", "seed", "status", "created"):
            assert key in f.attrs, key
        assert f.attrs["status"] == "ok"
        assert "ship=supply" in json.loads(f.attrs["overrides"])
        n = f["time"].shape[0]
        assert n == 121 and f["eta"].shape == (n, 3) and f["controller/theta"].shape == (n, 3, 20)
    res = load_run(run_dir)
    metrics = json.loads((run_dir / "metrics.json").read_text())
    assert metrics["status"] == "ok"
    assert np.isclose(metrics["metrics"]["mean_abs_north"], res.metrics["mean_abs_north"])
    assert "name: state3" in res.config
    # The measurement is the true state plus noise of the configured size (0.05 m, 0.1 deg).
    noise = res["eta_measured"] - res["eta"]
    assert 0.03 < noise[:, 0].std() < 0.07 and 0.05 < np.rad2deg(noise[:, 2].std()) < 0.15
    assert not list(run_dir.glob("*.tmp")) and not list(run_dir.glob(".*.tmp"))


def test_import_mss_writes_a_ship_config_that_runs(mss_dir, tmp_path):
    cmd = [sys.executable, "-m", "dpexp.cli", "ship", "import-mss", str(mss_dir / "supply.mat"), "--name",
           "mine", "--out", str(tmp_path / "conf" / "ship")]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    hint = out.stdout.split("use it with: ")[1].splitlines()[0].split()
    run = subprocess.run([sys.executable, "-m", "dpexp.cli", *hint[1:], "sim.duration=10",
                          f"hydra.run.dir={tmp_path / 'run'}"], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    assert load_run(tmp_path / "run").attrs["wave_model"].startswith("mss:supply.mat")
