"""Tests of dpexp.physics.hydro: MSS importer, defect correction, LF matrices, RAO/drift lookup, ship config
export.

The MSS vessel files are read from tests.conftest.MSS_DIR (never copied into the repo); tests that need them
skip when that folder is absent. The expected 3x3 matrices are those of MSS supply.mat and semisub.mat (commit
736a3d1) written in the ship configs, dpexp/conf/ship/*.yaml (values and comments).
"""

from __future__ import annotations

import dataclasses
import functools
import os
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dpexp.apps import ship_import
from dpexp.physics import hydro
from dpexp.physics.hydro import HydroDB

# on one pytest-xdist worker: its module fixtures are computed once
pytestmark = pytest.mark.xdist_group("hydro")


def _mss_dir() -> Path:
    if os.environ.get("DPEXP_MSS_DIR"):
        return Path(os.environ["DPEXP_MSS_DIR"])
    here = Path(__file__).resolve()
    root = next((p for p in here.parents if (p / "pyproject.toml").is_file()), here.parents[1])
    return root.parent / "shared" / "mss"


MSS = _mss_dir()
needs_mss = pytest.mark.skipif(not (MSS / "supply.mat").is_file() or not (MSS / "semisub.mat").is_file(),
                               reason=f"MSS vessel files not found in {MSS}")
KEYS = ("drift_X", "drift_Y", "drift_N", "rao_surge", "rao_sway", "rao_yaw")
TWO_PI = 2 * np.pi


@functools.cache
def _load(stem: str, correct: bool) -> HydroDB:
    path = MSS / f"{stem}.mat"
    if not path.is_file():
        pytest.skip(f"MSS vessel file {path} not found")
    return hydro.load_mss(path, correct=correct)


@pytest.fixture(scope="module", params=["supply", "semisub"])
def raw(request: pytest.FixtureRequest) -> HydroDB:
    return _load(request.param, correct=False)


@pytest.fixture(scope="module")
def supply() -> HydroDB:
    return _load("supply", correct=True)


@pytest.fixture(scope="module")
def semisub() -> HydroDB:
    return _load("semisub", correct=True)


# ------------------------------------------------------------ loading, main data, LF matrices (MSS files)
@needs_mss
def test_main_dimensions(supply: HydroDB, semisub: HydroDB) -> None:
    assert supply.main["Lpp"] == pytest.approx(82.8, rel=1e-6)
    assert supply.main["m"] == pytest.approx(6.362e6, rel=1e-3)
    assert semisub.main["Lpp"] == pytest.approx(115.0, rel=1e-9)
    assert (semisub.main["B"], semisub.main["T"]) == pytest.approx((80.0, 21.0))
    assert semisub.main["m"] == pytest.approx(5.198e7, rel=1e-3)
    assert all(isinstance(v, float) for v in supply.main.values())
    assert {"Lpp", "B", "T", "m", "rho", "g"} <= set(supply.main) & set(semisub.main)


@needs_mss
def test_shapes_and_grids(supply: HydroDB, semisub: HydroDB) -> None:
    for db, nf, nw in ((supply, 36, 36), (semisub, 31, 29)):
        assert db.MRB.shape == db.C.shape == db.Bv.shape == (6, 6)
        assert db.A.shape == db.B.shape == (6, 6, nf) and db.freqs.shape == (nf,)
        assert db.rao.shape == db.drift.shape == (3, nw, 36) and db.wave_grid.shape == (nw,)
        assert np.iscomplexobj(db.rao) and not np.iscomplexobj(db.drift)
        np.testing.assert_allclose(np.degrees(db.headings), np.arange(0, 360, 10), atol=1e-9)
        assert np.all(np.diff(db.freqs) > 0) and np.all(np.diff(db.wave_grid) > 0)
        assert Path(db.source).is_absolute() and len(db.sha256) == 64 and db.corrected
    assert supply.freqs[0] == pytest.approx(0.105, abs=1e-3)
    assert supply.freqs[-1] == pytest.approx(3.14, abs=0.01)
    assert semisub.freqs[0] == 0.0 and semisub.freqs[-1] == pytest.approx(10.0)
    # the sha256 of MSS supply.mat at commit 736a3d1
    assert supply.sha256 == "77b10b55ca70b86809528376bd0bda1eb7b53cd082e6b22c670de98d4dbb9f14"


MSS_MATRICES = {  # (ship, mass option, damping option): (M, D) as in dpexp/conf/ship/*.yaml
    ("supply", "lf", "lf"): (
        [[7.2085e6, 0, 0], [0, 9.1791e6, -4.0592e7], [0, -4.0592e7, 4.0672e9]],
        [[1.2987e5, 0, 0], [0, 8.2783e4, -358], [0, -358, 1.8317e8]]),
    ("supply", "dp_block", "dp_block"): (
        [[6.8177e6, 0, 0], [0, 7.8784e6, -4.5028e7], [0, -4.5028e7, 3.8265e9]],
        [[4.5465e5, 0, 0], [0, 1.1639e6, -8.36e4], [0, -8.36e4, 7.0951e8]]),
    ("semisub", "lf", "lf"): (np.diag([6.5392e7, 9.8770e7, 1.2410e11]),
                              np.diag([1.3078e6, 9.8770e5, 6.2048e9])),
    ("semisub", "dp_block", "dp_block"): (np.diag([5.9343e7, 8.5912e7, 1.1066e11]),
                                          np.diag([1.3078e6, 9.8770e5, 6.2048e9])),
}


@needs_mss
@pytest.mark.parametrize("key", list(MSS_MATRICES), ids=lambda k: "-".join(k))
def test_lf_matrices_match_mss_values(key: tuple[str, str, str], supply: HydroDB, semisub: HydroDB) -> None:
    db = {"supply": supply, "semisub": semisub}[key[0]]
    M, D = hydro.lf_matrices(db, mass=key[1], damping=key[2])
    M_ref, D_ref = (np.asarray(x, dtype=float) for x in MSS_MATRICES[key])
    np.testing.assert_allclose(M, M_ref, rtol=1e-3, atol=1e-6 * np.abs(M_ref).max())
    np.testing.assert_allclose(D, D_ref, rtol=2e-3, atol=1e-6 * np.abs(D_ref).max())


@needs_mss
def test_lf_matrices_options_are_independent(supply: HydroDB) -> None:
    M_lf, D_lf = hydro.lf_matrices(supply, "lf", "lf")
    M_dp, D_dp = hydro.lf_matrices(supply, "dp_block", "dp_block")
    M_mix, D_mix = hydro.lf_matrices(supply, "lf", "dp_block")
    np.testing.assert_array_equal(M_mix, M_lf)
    np.testing.assert_array_equal(D_mix, D_dp)
    assert not np.allclose(M_lf, M_dp) and not np.allclose(D_lf, D_dp)
    with pytest.raises(ValueError, match="mass and damping"):
        hydro.lf_matrices(supply, "A0", "lf")


@needs_mss
def test_fluid_memory(supply: HydroDB, semisub: HydroDB) -> None:
    assert set(supply.fluid_memory.pairs) == {(0, 0), (1, 1), (1, 2), (2, 1), (2, 2)}
    assert set(semisub.fluid_memory.pairs) == {(0, 0), (1, 1), (2, 2)}
    np.testing.assert_allclose(semisub.fluid_memory.MA, semisub.A[:, :, -1][np.ix_((0, 1, 5), (0, 1, 5))],
                               rtol=1e-6, atol=1.0)  # A(10 rad/s) is A(inf) in semisub.mat
    for db in (supply, semisub):
        for (i, j), (Ar, Br, Cr) in db.fluid_memory.pairs.items():
            n = Ar.shape[0]
            assert Ar.shape == (n, n) and Br.shape == (n, 1) and Cr.shape == (1, n)
            assert np.linalg.eigvals(Ar).real.max() < 0
            if i == j:  # Re K(jw) of the fit approximates the potential damping B_ii(w) of the main file
                dof = (0, 1, 5)[i]
                w = db.freqs[(db.freqs > 0) & (db.freqs < 5)]
                K = np.array([(Cr @ np.linalg.solve(1j * x * np.eye(n) - Ar, Br))[0, 0] for x in w])
                b = db.B[dof, dof, (db.freqs > 0) & (db.freqs < 5)]
                assert np.abs(K.real - b).max() < 0.3 * np.abs(b).max()


@needs_mss
def test_abc_path_none_when_absent(tmp_path: Path) -> None:
    os.symlink(MSS / "supply.mat", tmp_path / "supply.mat")
    assert hydro.load_mss(tmp_path / "supply.mat").fluid_memory is None
    db = hydro.load_mss(tmp_path / "supply.mat", abc_path=MSS / "supplyABC.mat")
    assert db.fluid_memory is not None and db.fluid_memory.MA.shape == (3, 3)


# ------------------------------------------------------------ data defects and their fix (README physics)
@needs_mss
def test_raw_defects_detected(raw: HydroDB) -> None:
    res, diag = hydro.symmetry_residual(raw), hydro.diagnose_tables(raw)
    assert not raw.corrected
    if raw.name == "supply":  # yaw drift mirrored like heave: N(-b) = +N(b)
        assert res["drift_N"] > 0.5 and res["drift_X"] < 1e-12 and res["drift_Y"] < 1e-6
        assert diag == {**dict.fromkeys(KEYS, "ok"), "drift_N": "wrong_sign_mirror"}
    else:  # 190-350 deg copied from 10-170 deg without reversing the heading order
        assert res["drift_X"] > 0.5 and res["drift_N"] > 0.5 and res["drift_Y"] > 1e-6
        assert diag == {**dict.fromkeys(KEYS, "ok"), **dict.fromkeys(KEYS[:3], "copied_unreversed")}


@needs_mss
def test_raw_rao_tables_are_exact_mirrors(raw: HydroDB) -> None:
    off_centre = hydro.symmetry_residual(raw, include_centre=False)
    full = hydro.symmetry_residual(raw)
    for key in KEYS[3:]:
        assert off_centre[key] < 1e-12, key
        assert full[key] < 1e-5, key  # sway/yaw at 0 and 180 deg: rounding noise, not exactly zero


@needs_mss
def test_corrected_tables_are_symmetric(raw: HydroDB) -> None:
    fixed = hydro.correct_tables(raw)
    assert fixed.corrected
    assert max(hydro.symmetry_residual(fixed).values()) < 1e-12
    assert set(hydro.diagnose_tables(fixed).values()) == {"ok"}
    stb = slice(1, 18)  # 10-170 deg: what ShipX/WAMIT computed, kept as stored
    np.testing.assert_array_equal(fixed.drift[:, :, stb], raw.drift[:, :, stb])
    np.testing.assert_array_equal(fixed.rao[:, :, stb], raw.rao[:, :, stb])
    np.testing.assert_allclose(fixed.rao, raw.rao, rtol=0, atol=2e-6 * np.abs(raw.rao).max())
    port = slice(19, 36)
    if raw.name == "supply":
        np.testing.assert_array_equal(fixed.drift[0, :, port], raw.drift[0, :, port])
        np.testing.assert_allclose(fixed.drift[2, :, port], -raw.drift[2, :, port], atol=1e-6 * 2.2e6)
    else:
        assert not np.allclose(fixed.drift[0, :, port], raw.drift[0, :, port])


@needs_mss
def test_load_corrects_by_default(raw: HydroDB) -> None:
    db = hydro.load_mss(raw.source)
    assert db.corrected
    np.testing.assert_array_equal(db.drift, hydro.correct_tables(raw).drift)


# ---------------------------------------------------------------- lookups
@needs_mss
@settings(max_examples=60, deadline=None)
@given(i=st.integers(0, 35), j=st.integers(0, 1000), n=st.integers(-3, 3), correct=st.booleans())
def test_lookup_on_grid_points_equals_table(i: int, j: int, n: int, correct: bool) -> None:
    db = _load("supply" if j % 2 else "semisub", correct)
    j %= db.wave_grid.size
    w, b = np.array([db.wave_grid[j]]), np.array([db.headings[i] + n * TWO_PI])
    scale = np.abs(db.drift).max(axis=(1, 2))
    np.testing.assert_allclose(hydro.rao_at(db, w, b)[:, 0], db.rao[:, j, i], rtol=1e-12, atol=1e-14)
    for method in ("interp", "mss_floor"):
        got = hydro.drift_at(db, w, b, method)[:, 0]
        assert np.all(np.abs(got - db.drift[:, j, i]) <= 1e-12 * scale), method
    if correct:  # MSS's amplitude/phase lookup on the 0-180 deg half, mirrored: same values on the grid
        np.testing.assert_allclose(hydro.rao_at(db, w, b, "mss")[:, 0], db.rao[:, j, i],
                                   rtol=1e-9, atol=1e-12)


@needs_mss
@settings(max_examples=60, deadline=None)
@given(w=st.floats(0.0, 4.0), b=st.floats(-20.0, 20.0), n=st.integers(-5, 5), ship=st.booleans())
def test_lookup_is_periodic_in_beta(w: float, b: float, n: int, ship: bool) -> None:
    db = _load("supply" if ship else "semisub", True)
    o, b1, b2 = np.array([w]), np.array([b]), np.array([b + n * TWO_PI])
    for method in ("complex", "mss"):
        h1, h2 = hydro.rao_at(db, o, b1, method), hydro.rao_at(db, o, b2, method)
        np.testing.assert_allclose(h1, h2, rtol=1e-9, atol=1e-9 * np.abs(db.rao).max())
    for method in ("interp", "mss_floor"):
        d1, d2 = hydro.drift_at(db, o, b1, method), hydro.drift_at(db, o, b2, method)
        np.testing.assert_allclose(d1, d2, rtol=1e-9, atol=1e-9 * np.abs(db.drift).max())


@needs_mss
def test_lookup_between_grid_points(supply: HydroDB) -> None:
    db, j, i = supply, 20, 3  # midway between 30 and 40 deg, and between two table frequencies
    w = np.array([0.5 * (db.wave_grid[j] + db.wave_grid[j + 1])])
    b = np.radians([35.0])
    expect = 0.25 * db.rao[:, j:j + 2, i:i + 2].sum(axis=(1, 2))
    np.testing.assert_allclose(hydro.rao_at(db, w, b)[:, 0], expect, rtol=1e-12)
    expect = 0.25 * db.drift[:, j:j + 2, i:i + 2].sum(axis=(1, 2))
    np.testing.assert_allclose(hydro.drift_at(db, w, b)[:, 0], expect, rtol=1e-12)
    floor = 0.5 * (db.drift[:, j, i] + db.drift[:, j + 1, i])
    np.testing.assert_allclose(hydro.drift_at(db, w, b, "mss_floor")[:, 0], floor, rtol=1e-12)
    np.testing.assert_allclose(hydro.drift_at(db, w, b + 1e-3, "mss_floor"), hydro.drift_at(db, w, b - 1e-3,
                               "mss_floor"))
    # port side: sway and yaw change sign, surge does not (corrected tables)
    mirrored = hydro.rao_at(db, w, -b)[:, 0] * np.array([1, -1, -1])
    np.testing.assert_allclose(mirrored, hydro.rao_at(db, w, b)[:, 0], rtol=1e-12)


@needs_mss
def test_frequency_range_edges(semisub: HydroDB) -> None:
    db, b = semisub, np.radians([0.0, 90.0, 215.0])
    top, bottom = db.wave_grid[-1], db.wave_grid[0]
    assert np.all(hydro.rao_at(db, np.full(3, top * 1.01), b) == 0)
    assert np.all(hydro.rao_at(db, np.full(3, top * 1.01), b, "mss") == 0)
    np.testing.assert_allclose(hydro.drift_at(db, np.full(3, 2.5), b), hydro.drift_at(db, np.full(3, top), b))
    assert np.all(hydro.drift_at(db, np.full(3, 2.5), b, above="zero") == 0)
    below, at = hydro.rao_at(db, np.full(3, bottom / 2), b), hydro.rao_at(db, np.full(3, bottom), b)
    np.testing.assert_allclose(below, at)
    assert hydro.rao_at(db, np.full(3, top), b).shape == (3, 3)
    with pytest.raises(ValueError):
        hydro.rao_at(db, b, b, method="amp")
    with pytest.raises(ValueError):
        hydro.drift_at(db, b, b, method="floor")


# ---------------------------------------------------------------- synthetic database: runs without MSS files
def _synthetic(defect: bool = False) -> HydroDB:
    w = np.array([0.2, 0.5, 1.0, 2.0])
    h = np.radians(np.arange(0.0, 360.0, 30.0))
    W, H = np.meshgrid(w, h, indexing="ij")
    rao = np.stack([W * np.cos(H) * (1 + 0.5j), W * np.sin(H) * (2 - 1j), W**2 * np.sin(2 * H) * 1j])
    drift = np.stack([W * (np.cos(H) + 0.3 * np.cos(2 * H)) + 0.1, -W * np.sin(H),
                      W**2 * (np.sin(2 * H) + 0.5 * np.sin(H))])
    if defect:
        drift[2, :, 7:] *= -1  # yaw drift mirrored like heave, as in supply.mat
    eye = np.eye(6)
    return HydroDB(name="synthetic", source="/nonexistent/synthetic.mat", sha256="0" * 64,
                   main={"Lpp": 50.0, "B": 10.0, "T": 3.0, "m": 1e6, "rho": 1025.0, "g": 9.81},
                   MRB=1e6 * eye, A=np.stack([k * 1e5 * eye for k in (2.0, 1.0)], axis=2),
                   B=np.stack([k * 1e3 * eye for k in (1.0, 5.0)], axis=2), C=eye, Bv=1e4 * eye,
                   freqs=np.array([0.1, 3.0]), headings=h, rao=rao, drift=drift, fluid_memory=None,
                   corrected=False, wave_freqs=w)


@settings(max_examples=100, deadline=None)
@given(w=st.floats(0.2, 2.0), i=st.integers(0, 11), n=st.integers(-2, 2))
def test_synthetic_interpolation_is_linear_in_frequency(w: float, i: int, n: int) -> None:
    db = _synthetic()
    b = db.headings[i]
    got = hydro.rao_at(db, np.array([w]), np.array([b + n * TWO_PI]))[:, 0]
    j = np.searchsorted(db.wave_grid, w, side="right") - 1
    j = min(j, 2)
    g = (w - db.wave_grid[j]) / (db.wave_grid[j + 1] - db.wave_grid[j])
    expect = (1 - g) * db.rao[:, j, i] + g * db.rao[:, j + 1, i]
    np.testing.assert_allclose(got, expect, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(got[0], w * np.cos(b) * (1 + 0.5j), rtol=1e-10, atol=1e-12)  # linear in w


def test_synthetic_defect_detection_and_correction() -> None:
    bad = _synthetic(defect=True)
    assert hydro.diagnose_tables(bad)["drift_N"] == "wrong_sign_mirror"
    assert hydro.symmetry_residual(bad)["drift_N"] > 1.0
    good = hydro.correct_tables(bad)
    assert max(hydro.symmetry_residual(good).values()) < 1e-12
    np.testing.assert_allclose(good.drift, _synthetic().drift, atol=1e-12)
    np.testing.assert_allclose(good.rao, _synthetic().rao, atol=1e-12)
    copied = _synthetic()
    copied.drift[:, :, 7:] = copied.drift[:, :, 1:6]
    assert hydro.diagnose_tables(copied)["drift_X"] == "copied_unreversed"
    skew = _synthetic()
    skew.drift[0, :, 8] += 0.3
    assert hydro.diagnose_tables(skew)["drift_X"] == "asymmetric"


def test_synthetic_lf_matrices() -> None:
    M, D = hydro.lf_matrices(_synthetic(), "lf", "dp_block")
    np.testing.assert_allclose(M, 1.2e6 * np.eye(3))
    np.testing.assert_allclose(D, (5e3 + 1e4) * np.eye(3))


# ---------------------------------------------------------------- ship config export
def _check_config(db: HydroDB, path: Path, hydro_file: str) -> None:
    from omegaconf import OmegaConf

    cfg = OmegaConf.to_container(OmegaConf.load(path))
    assert list(cfg) == ["name", "description", "Lpp", "B", "T", "mass", "M", "D", "hydro_file", "matrices",
                         "fluid_memory", "crossflow", "crossflow_cd", "wind"]
    M, D = hydro.lf_matrices(db, "lf", "lf")
    np.testing.assert_allclose(np.array(cfg["M"], dtype=float), M, rtol=1e-5, atol=1e-6 * np.abs(M).max())
    np.testing.assert_allclose(np.array(cfg["D"], dtype=float), D, rtol=1e-5, atol=1e-6 * np.abs(D).max())
    for key, main_key in (("Lpp", "Lpp"), ("B", "B"), ("T", "T"), ("mass", "m")):
        assert isinstance(cfg[key], float) and cfg[key] == pytest.approx(db.main[main_key], rel=1e-5)
    assert cfg["hydro_file"] == hydro_file and Path(db.source).name in cfg["description"]
    assert set(cfg["wind"]) == {"AF", "AL", "sL", "Loa", "vessel_type"}
    assert cfg["wind"]["Loa"] == pytest.approx(db.main["Lpp"], rel=1e-5) and cfg["wind"]["sL"] == 0.0
    assert cfg["wind"]["AF"] > 0 and cfg["wind"]["AL"] > 0
    text = path.read_text()
    assert text.startswith("# Generated") and db.sha256 in text and db.source in text
    assert [p.name for p in path.parent.iterdir()] == [path.name]  # no temp file left behind


def test_ship_config_synthetic(tmp_path: Path) -> None:
    db = _synthetic()
    out = ship_import.write_ship_config(db, "synth", tmp_path / "ship" / "synth.yaml", "data/synth.mat")
    assert out == tmp_path / "ship" / "synth.yaml"
    _check_config(db, out, "data/synth.mat")
    assert ship_import.ship_config_yaml(db, "synth", "x").count("\n") == out.read_text().count("\n")


@needs_mss
def test_ship_config_from_mss(tmp_path: Path, supply: HydroDB, semisub: HydroDB) -> None:
    for db in (supply, semisub):
        out = tmp_path / db.name / f"{db.name}.yaml"
        ship_import.write_ship_config(db, db.name, out, str(MSS / f"{db.name}.mat"))
        _check_config(db, out, str(MSS / f"{db.name}.mat"))
    text = (tmp_path / "supply" / "supply.yaml").read_text()
    ship_import.write_ship_config(dataclasses.replace(supply, main={**supply.main, "Lpp": 90.0}), "supply",
                            tmp_path / "supply" / "supply.yaml", "x.mat")  # atomic overwrite
    assert (tmp_path / "supply" / "supply.yaml").read_text() != text
