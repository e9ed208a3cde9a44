"""Theorem 1 along a run (dpexp.apps.report.theorem1) and the network's share of tau
(dpexp.apps.report.network_share): the term decomposition of eq. 23 against the logged tau, V2a(t) against
the eq. 32 bound with ideal sensors (and a wrong mu caught), theorem1.csv's columns, the share numbers of
a synthetic case."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest

from dpexp.apps.api import compose, simulate
from dpexp.apps.report import cases as cs
from dpexp.apps.report import law_terms, network_share, theorem1

# on one pytest-xdist worker: its module fixtures are computed once
pytestmark = pytest.mark.xdist_group("theorem1")

DURATION = 30.0  # s: short runs (the kernels are compiled once per session)


def _run(*overrides: str):
    return simulate(compose(["experiment=example1", f"sim.duration={DURATION}", *overrides]))


@pytest.fixture(scope="module")
def ideal() -> dict:
    """Proposed law and baseline, Example 1's sea, ideal sensors: the theorem's exact-state setting."""
    return {law: _run("sensors=ideal", f"controller={law}") for law in ("proposed", "baseline")}


@pytest.fixture(scope="module")
def paper_sensors():
    """The proposed law with the paper's sensors (noise, low-pass, notch)."""
    return _run()


def _four(ideal: dict) -> dict[str, list]:
    """The four paper cases' keys filled with the short ideal-sensor runs."""
    return {c.key: [ideal[c.law]] for c in cs.CASES}


@pytest.mark.parametrize("which", ["proposed", "baseline", "paper"])
def test_terms_sum_to_logged_tau(ideal, paper_sensors, which):
    run = paper_sensors if which == "paper" else ideal[which]
    dec = law_terms.decompose(run)
    tau = run.signals["tau"]
    scale = np.abs(tau).max(axis=0)
    assert np.all(np.abs(dec["tau"] - tau) <= 1e-9 * scale)
    np.testing.assert_allclose(dec["alpha1_dot"], run.signals["controller/alpha1_dot"], rtol=1e-9, atol=1e-15)
    if which == "baseline":
        assert not np.any(dec["robust"])
    else:
        assert np.abs(dec["robust"]).max() > 0.0


@pytest.mark.parametrize("law", ["proposed", "baseline"])
def test_v2a_below_eq32_bound_with_ideal_sensors(ideal, law):
    row, v, b = theorem1.row(ideal[law])
    assert row["holds"] and np.all(v <= b * (1.0 + 1e-12))
    assert v[0] == pytest.approx(b[0]) and row["V2a0"] == v[0]
    assert row["mu_slack"] > 1.0  # the printed mu passes with room


@pytest.mark.parametrize("law", ["proposed", "baseline"])
def test_wrong_mu_is_caught(ideal, law):
    """The check can fail: mu beyond the slack the run leaves makes V2a exceed the eq. 32 bound."""
    run = ideal[law]
    slack = theorem1.row(run)[0]["mu_slack"]
    row, v, b = theorem1.row(run, mu_factor=3.0 * slack)
    assert not row["holds"] and np.any(v > b)


def test_constants_of_the_printed_gains(ideal):
    k = theorem1.constants(ideal["proposed"])
    assert k["mu"] == pytest.approx(5e-5) and k["mu_by"] == "sigma_3 Gamma_3 / 2"
    assert k["mu_next"] == pytest.approx(5e-4)
    assert k["C"] >= 1e3 and k["C_rho"] == 1e3
    assert k["delta"] == pytest.approx(k["d_star"] + k["eps_star"] + k["c_star"])
    d = np.linalg.norm(ideal["proposed"].signals["disturbance"], axis=1).max()
    assert k["d_star"] == pytest.approx(d)
    assert theorem1.constants(ideal["baseline"])["c_star"] == 0.0


def test_theorem1_csv(ideal, tmp_path):
    files, lines = theorem1.write(tmp_path, _four(ideal))
    names = {f.name for f in files}
    assert {"theorem1.csv", "theorem1.md", "fig_theorem1.png", "fig_theorem1.pdf"} <= names
    with open(tmp_path / "theorem1.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["case"] for r in rows] == [c.key for c in cs.CASES]
    for r in rows:
        assert {"mu", "C", "V2a0", "bound_z1"} <= set(r)
        assert math.sqrt(float(r["C"]) / float(r["mu"])) == pytest.approx(float(r["bound_z1"]), rel=1e-5)
        assert r["holds"] == "True"
    assert any("Theorem 1" in line for line in lines)


def test_share_numbers_of_a_synthetic_case():
    n = 1000
    t = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    ones = np.ones((n, 3))
    terms = {"coupling": 0.0 * ones, "damping": -1.0 * ones, "nn": 2.0 * ones,
             "robust": 3.0 * ones + np.sin(t)[:, None]}
    terms["tau"] = sum(terms[k] for k in network_share.TERMS)
    load = 2.0 * ones + 0.5 * np.sin(t)[:, None]
    beta = np.stack([np.ones(n), 1.0 + 0.1 * np.sin(t)], axis=1)
    (r, *_) = network_share.stats(terms, load, beta)
    assert r["robust_rms"] == pytest.approx(math.sqrt(9.0 + 0.5))
    assert r["robust_mean"] == pytest.approx(3.0) and r["tau_mean"] == pytest.approx(4.0)
    assert r["damping_share"] == pytest.approx(1.0 / 6.0) and r["nn_share"] == pytest.approx(2.0 / 6.0)
    assert r["robust_share"] == pytest.approx(3.0 / 6.0) and r["coupling_share"] == 0.0
    assert r["nn_of_tau"] == pytest.approx(0.5) and r["robust_of_tau"] == pytest.approx(0.75)
    assert sum(r[f"{k}_of_tau"] for k in network_share.TERMS) == pytest.approx(1.0)
    assert r["tau_of_load"] == pytest.approx(2.0)
    assert r["nn_cv"] == 0.0 and math.isnan(r["corr_nn_load"])  # a constant network term
    assert r["beta_cv_max"] == pytest.approx(0.1 / math.sqrt(2.0))
    assert r["beta_cv_mean"] == pytest.approx(0.05 / math.sqrt(2.0))


def test_network_share_files(ideal, tmp_path):
    files, lines = network_share.write(tmp_path, _four(ideal))
    assert {f.name for f in files} == {"network_share.csv", "network_share.md"}
    with open(tmp_path / "network_share.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 4 * 2 * 3 and tuple(rows[0]) == network_share.COLUMNS
    assert {r["window"] for r in rows} == {"run", "second_half"}  # nothing settles in 30 s
    sentence = network_share.bias_sentence(network_share.compute(_four(ideal)))
    assert "bias estimate" in sentence and "%" in sentence
    assert sentence in lines
