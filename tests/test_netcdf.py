"""Self-describing run files (schema version 2): netCDF4 dimensions read by xarray through h5netcdf, units
that pint parses, long names, provenance, metric units, RunResult.to_xarray / to_dataframe, and version 1
files still read."""

from pathlib import Path

import h5py
import numpy as np
import pandas as pd
import pytest

from dpexp.io.store import RunResult, load_run, read_header, write_run
from dpexp.io.variables import split

xr = pytest.importorskip("xarray")
pytest.importorskip("h5netcdf")
pint = pytest.importorskip("pint")
V1 = Path(__file__).parent / "data" / "run_v1.h5"  # written by schema version 1's writer (20 s, log 1 s)
N = 41


def sample() -> RunResult:
    rng = np.random.default_rng(0)
    sig = {"time": np.arange(N) * 0.5, "eta": rng.normal(size=(N, 3)), "nu": rng.normal(size=(N, 3)),
           "tau": rng.normal(size=(N, 3)), "controller/theta": rng.normal(size=(N, 3, 4)),
           "controller/delta_hat": rng.normal(size=N), "controller/rbf_centers": rng.normal(size=(4, 6)),
           "controller/rbf_widths": np.ones(4), "waves/omega": np.linspace(0.3, 2.0, 7),
           "actuators/thrust": rng.normal(size=(N, 5)), "ship/M": np.diag([1e6, 1e6, 1e9])}
    units = {"time": "s", "eta": "m, m, rad", "nu": "m/s, m/s, rad/s", "tau": "N, N, N m",
             "controller/theta": "N, N, N m", "controller/delta_hat": "N", "controller/rbf_widths": "1",
             "controller/rbf_centers": "m/s, m/s, rad/s, m/s^2, m/s^2, rad/s^2", "waves/omega": "rad/s",
             "actuators/thrust": "N"}
    return RunResult(sig, units, "ok", {"settling_time": 12.5, "iae_yaw": 0.25, "theta_norm": 3.0},
                     "a: 1\n", ["x=1"], 7, {"ship": "s"},
                     ["controller/rbf_centers", "controller/rbf_widths", "waves/omega", "ship/M"])


@pytest.fixture
def run_file(tmp_path) -> Path:
    return write_run(tmp_path / "run.h5", sample())


def _parses(units: str) -> None:
    pint.UnitRegistry().parse_units(units)


def test_xarray_opens_a_run_file_with_named_dimensions_time_as_coordinate_and_units(run_file):
    with xr.open_dataset(run_file, engine="h5netcdf") as ds:
        assert ds["eta"].dims == ("time", "component") and ds["tau"].dims == ("time", "dof")
        assert "time" in ds.coords and ds["time"].attrs["units"] == "s"
        np.testing.assert_array_equal(ds["time"].values, sample()["time"])
        assert list(ds["component"].values) == ["north", "east", "yaw"]
        assert list(ds["dof"].values) == ["surge", "sway", "yaw"]
        assert list(ds["eta"].attrs["component_units"]) == ["m", "m", "rad"]
        assert "units" not in ds["eta"].attrs
        assert ds["eta"].attrs["long_name"] and ds["nu"].attrs["long_name"]
        for name in ds.variables:
            attrs = ds[name].attrs
            for unit in [attrs["units"]] if "units" in attrs else list(attrs.get("component_units", [])):
                _parses(unit)
        eta = ds["eta"].sel(component="yaw").values
        np.testing.assert_array_equal(eta, sample()["eta"][:, 2])
        assert ds.attrs["schema_version"] == 2 and ds.attrs["status"] == "ok"
    with xr.open_dataset(run_file, engine="h5netcdf", group="controller") as ctl:
        assert ctl["theta"].dims == ("time", "dof", "basis") and ctl["delta_hat"].attrs["units"] == "N"
        assert ctl["rbf_centers"].dims == ("basis", "rbf_input")
    with xr.open_dataset(run_file, engine="h5netcdf", group="actuators") as act:
        assert act["thrust"].dims == ("time", "thruster") and act["thrust"].attrs["units"] == "N"
    tree = xr.open_datatree(run_file, engine="h5netcdf")
    assert "time" in tree["controller"].dataset.coords  # inherited from the root group
    with xr.open_dataset(run_file, engine="h5netcdf", group="ship") as ship:
        assert ship["M"].dims == ("dof", "dof_col") and ship["M"].values[2, 2] == 1e9


def test_split_gives_one_variable_per_component_with_its_own_units(run_file):
    with xr.open_dataset(run_file, engine="h5netcdf") as ds:
        parts = split(ds)
    assert parts["eta_north"].attrs["units"] == "m" and parts["eta_yaw"].attrs["units"] == "rad"
    assert parts["tau_yaw"].attrs["units"] == "N m" and "eta" not in parts
    assert parts["eta_yaw"].dims == ("time",)
    quantity = pint.UnitRegistry().Quantity(parts["eta_yaw"].values, parts["eta_yaw"].attrs["units"])
    np.testing.assert_allclose(quantity.to("deg").magnitude, np.rad2deg(sample()["eta"][:, 2]))


def test_to_xarray_matches_the_file(run_file):
    mem = sample().to_xarray()
    with xr.open_dataset(run_file, engine="h5netcdf") as ds:
        for name in ("eta", "nu", "tau"):
            assert mem[name].dims == ds[name].dims
            xr.testing.assert_equal(mem[name].reset_coords(drop=True), ds[name].reset_coords(drop=True))
            assert mem[name].attrs == {k: list(v) if k == "component_units" else v
                                       for k, v in ds[name].attrs.items()}
    assert mem["controller/theta"].dims == ("time", "dof", "basis")
    assert mem["waves/omega"].dims == ("wave",) and mem.attrs["seed"] == 7


def test_to_dataframe_is_indexed_by_time_with_a_unit_per_column():
    frame = sample().to_dataframe()
    assert frame.index.name == "time" and len(frame) == N
    np.testing.assert_array_equal(frame["eta/yaw"], sample()["eta"][:, 2])
    units = frame.attrs["units"]
    assert units["eta/north"] == "m" and units["eta/yaw"] == "rad" and units["tau/yaw"] == "N m"
    assert units["controller/theta/yaw/3"] == "N m" and units["actuators/thrust/4"] == "N"
    assert "waves/omega" not in frame.columns and "controller/delta_hat" in frame.columns
    assert set(units) == {"time", *frame.columns}


def test_provenance_and_metric_units_are_in_the_file(run_file):
    with h5py.File(run_file) as f:
        for key in ("dpexp_version", "numpy_version", "scipy_version", "numba_version", "h5py_version",
                    "hydra_core_version", "python_version", "git_commit", "git_dirty"):
            assert key in f.attrs, key
        assert f.attrs["numpy_version"] == np.__version__ and f.attrs["h5py_version"] == h5py.__version__
        units = dict(f["metrics/units"].attrs)
    assert units == {"settling_time": "s", "iae_yaw": "rad s", "theta_norm": ""}
    assert read_header(run_file).metrics == {"settling_time": 12.5, "iae_yaw": 0.25, "theta_norm": 3.0}


def test_metric_units_all_parse():
    from dpexp.core.metrics import UNITS

    for unit in UNITS.values():
        if unit:
            _parses(unit)


def test_a_round_trip_keeps_signals_units_and_constants(run_file):
    back, res = load_run(run_file), sample()
    assert sorted(back.signals) == sorted(res.signals)  # no dimension scale among the signals
    for name, data in res.signals.items():
        np.testing.assert_array_equal(back[name], data)
        assert back.units[name] == res.units.get(name, ""), name
    assert sorted(back.constants) == sorted(res.constants)


@pytest.mark.skipif(not V1.exists(), reason="no version 1 fixture")
def test_version_1_files_are_still_read(tmp_path):
    with h5py.File(V1) as f:
        assert f.attrs["schema_version"] == 1 and "DIMENSION_LIST" not in f["eta"].attrs
    old = load_run(V1)
    assert old.status == "ok" and old["eta"].shape == (old["time"].shape[0], 3)
    assert old.units["eta"] == "m, m, rad" and "settling_time" in old.metrics
    assert read_header(V1).status == "ok"
    frame = old.to_dataframe()
    assert frame.attrs["units"]["eta/yaw"] == "rad"
    again = write_run(tmp_path / "run.h5", old)  # a version 1 run written again is a version 2 file
    with xr.open_dataset(again, engine="h5netcdf") as ds:
        assert ds["eta"].dims == ("time", "component")


def test_metrics_units_csv_sits_beside_metrics_csv(tmp_path):
    from dpexp.apps.sweep import UNITS_TABLE, update_table

    update_table(tmp_path, {"job": 0, "run_dir": "0", "status": "ok", "sim.seed": 1, "settling_time": 3.0,
                            "iae_north": 2.0})
    units = pd.read_csv(tmp_path / UNITS_TABLE, index_col="column", keep_default_na=False)["units"]
    table = pd.read_csv(tmp_path / "metrics.csv")
    assert list(units.index) == list(table.columns)
    assert units["settling_time"] == "s" and units["iae_north"] == "m s" and units["sim.seed"] == ""
