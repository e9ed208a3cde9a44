"""What the RBF network contributes to tau against the robust term and the backstepping terms (Hu et al.
2019, eq. 23), from the run files' logged signals (:mod:`dpexp.apps.report.law_terms`).

Per case, per DOF and per window (the whole run; after the settling time, or the second half of a run
that never settles):

- each term's RMS and mean, and its share of the force effort mean|term| / sum_terms mean|term|;
- each term's mean as a fraction of the mean force, mean(term) / mean(tau) (the fractions sum to 1: the
  terms sum to tau), and mean(tau) / mean(-d) (``/disturbance``; 1 at rest, not while the ship still
  moves: D nu then takes part of the load);
- the NN term's coefficient of variation std/|mean| and its correlation with -d;
- the basis outputs' variation: std_t(beta_j) / mean_t(beta_j), its maximum and mean over the nodes j.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from dpexp.apps.report import cases as cs
from dpexp.apps.report import law_terms as lt
from dpexp.io.atomic import atomic_write
from dpexp.io.store import RunResult

TERMS = lt.TERMS
COLUMNS = ("case", "law", "example", "window", "t_from", "dof",
           *(f"{k}_{q}" for k in (*TERMS, "tau") for q in ("rms", "mean")), *(f"{k}_share" for k in TERMS),
           "load_mean", "tau_of_load", *(f"{k}_of_tau" for k in TERMS), "nn_cv", "corr_nn_load",
           "beta_cv_max", "beta_cv_mean")


def _corr(a: np.ndarray, b: np.ndarray) -> float:
    """Pearson correlation of two series; NaN when either is constant."""
    sa, sb = float(np.std(a)), float(np.std(b))
    if sa == 0.0 or sb == 0.0:
        return math.nan
    return float(np.mean((a - a.mean()) * (b - b.mean())) / (sa * sb))


def _ratio(a: float, b: float) -> float:
    return a / b if b != 0.0 else math.nan


def stats(terms: dict[str, np.ndarray], load: np.ndarray, beta: np.ndarray) -> list[dict[str, float]]:
    """One window's numbers per DOF (a list of three dicts).

    Parameters
    ----------
    terms : dict
        ``coupling``, ``damping``, ``nn``, ``robust`` and ``tau``, each (n, 3) (eq. 23).
    load : ndarray (n, 3)
        -d(t), the force the law has to supply at rest (N, N, N m).
    beta : ndarray (n, l)
        The basis outputs (eq. 6).
    """
    mean_b = beta.mean(axis=0)
    cv = np.where(mean_b > 0.0, beta.std(axis=0) / np.where(mean_b > 0.0, mean_b, 1.0), np.nan)
    rows = []
    for i in range(3):
        r: dict[str, float] = {}
        for k in (*TERMS, "tau"):
            x = terms[k][:, i]
            r[f"{k}_rms"], r[f"{k}_mean"] = float(np.sqrt(np.mean(x * x))), float(np.mean(x))
        effort = {k: float(np.mean(np.abs(terms[k][:, i]))) for k in TERMS}
        total = sum(effort.values())
        r["load_mean"] = float(np.mean(load[:, i]))
        r["tau_of_load"] = _ratio(r["tau_mean"], r["load_mean"])
        for k in TERMS:
            r[f"{k}_share"] = _ratio(effort[k], total)
            r[f"{k}_of_tau"] = _ratio(r[f"{k}_mean"], r["tau_mean"])
        nn = terms["nn"][:, i]
        r["nn_cv"] = _ratio(float(np.std(nn)), abs(float(np.mean(nn))))
        r["corr_nn_load"] = _corr(nn, load[:, i])
        r["beta_cv_max"], r["beta_cv_mean"] = float(np.nanmax(cv)), float(np.nanmean(cv))
        rows.append(r)
    return rows


def windows(run: RunResult) -> list[tuple[str, float]]:
    """(name, start time): the whole run, and after the settling time (``/metrics``) or, for a run that
    never settles, its second half."""
    t = np.asarray(run.signals["time"], float)
    ts = float(run.metrics.get("settling_time", math.nan))
    after = ("settled", ts) if math.isfinite(ts) and ts < t[-1] else ("second_half", 0.5 * (t[0] + t[-1]))
    return [("run", float(t[0])), after]


def case_rows(run: RunResult) -> list[dict]:
    """Every window's per-DOF rows of one run (:func:`stats`, with window, t_from and dof)."""
    dec = lt.decompose(run)
    t = np.asarray(run.signals["time"], float)
    load = -np.asarray(run.signals["disturbance"], float)
    out = []
    for name, start in windows(run):
        m = t >= start
        rows = stats({k: dec[k][m] for k in (*TERMS, "tau")}, load[m], dec["beta"][m])
        out += [{"window": name, "t_from": start, "dof": dof, **r}
                for dof, r in zip(lt.DOFS, rows, strict=True)]
    return out


def compute(runs: dict[str, list]) -> dict[str, list[dict]]:
    """Per paper case (seed 0): :func:`case_rows`."""
    return {c.key: case_rows(runs[c.key][0]) for c in cs.CASES}


def _cell(x) -> str:
    if isinstance(x, float):
        return "" if math.isnan(x) else f"{x:.6g}"
    return str(x)


def write_csv(path: Path, rows: dict[str, list[dict]]) -> Path:
    """network_share.csv: a line per (case, window, DOF), :data:`COLUMNS`, atomically."""
    def write(tmp: Path) -> None:
        with open(tmp, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(COLUMNS)
            for key, rs in rows.items():
                c = cs.case_by_key(key)
                for r in rs:
                    w.writerow([key, c.law, c.example, *(_cell(r[name]) for name in COLUMNS[3:])])
    return atomic_write(path, write)


def _pct(x: float) -> str:
    return "-" if not math.isfinite(x) else f"{100 * x:.0f}%"


def markdown(rows: dict[str, list[dict]]) -> str:
    """The after-settling window per case and DOF: shares of the effort, fractions of the mean force, the
    NN term's variation and correlation with -d, the basis variation."""
    lines = ["| case | window | DOF | effort K2 z2 / J^T z1 / NN / h_r | of mean tau: K2 z2 / NN / h_r "
             "| mean tau / mean -d | NN std/mean | corr(NN, -d) | basis std/mean (max, mean) |",
             "|" + "---|" * 9]
    for key, rs in rows.items():
        for r in rs[3:]:
            share = " / ".join(_pct(r[f"{k}_share"]) for k in ("damping", "coupling", "nn", "robust"))
            part = " / ".join(_pct(r[f"{k}_of_tau"]) for k in ("damping", "nn", "robust"))
            lines.append(f"| {cs.case_by_key(key).label} | {r['window']} from {r['t_from']:.0f} s "
                         f"| {r['dof']} | {share} | {part} | {_pct(r['tau_of_load'])} | {r['nn_cv']:.3g} "
                         f"| {r['corr_nn_load']:.2f} | {_pct(r['beta_cv_max'])}, {_pct(r['beta_cv_mean'])} |")
    return "\n".join(lines) + "\n"


def _after(rows: dict[str, list[dict]], key: str) -> list[dict]:
    """The after-settling (or second-half) window's three DOF rows of a case."""
    return rows[key][3:]


def _dofs(rs: list[dict], name: str) -> str:
    return " / ".join(_pct(r[name]) for r in rs)


def _corrs(rs: list[dict]) -> str:
    return " / ".join(f"{r['corr_nn_load']:.2f}" for r in rs)


NAMES = {"damping": "-K2 z2", "coupling": "-J^T z1", "nn": "the network", "robust": "h_r"}


def _largest(rs: list[dict]) -> str:
    """Per DOF, the term whose mean supplies the largest fraction of the mean force."""
    return " / ".join(NAMES[max(TERMS, key=lambda k, r=r: np.nan_to_num(r[f"{k}_of_tau"], nan=-np.inf))]
                      for r in rs)


def bias_sentence(rows: dict[str, list[dict]]) -> str:
    """The report's sentence on the network as a bias estimator, in numbers (proposed law, both examples;
    the baseline, Example 1), from :func:`compute`'s rows."""
    p1, p2 = _after(rows, "proposed_example1"), _after(rows, "proposed_example2")
    b1 = _after(rows, "baseline_example1")
    cv1 = max(r["beta_cv_max"] for r in rows["proposed_example1"][:3])
    cv2 = max(r["beta_cv_max"] for r in rows["proposed_example2"][:3])
    coupling = max(abs(r["coupling_of_tau"]) for r in p1 + p2)
    return (f"With h = 5 the basis outputs barely move: std/mean of each beta_j over the run is at most "
            f"{_pct(cv1)} (proposed law, Ex. 1; {_pct(cv2)} Ex. 2), and after settling the network's output "
            f"has std/|mean| of at most {max(r['nn_cv'] for r in p1):.2g} (Ex. 1): it is a constant, a bias "
            f"estimate, but a small one. After settling its mean is {_dofs(p1, 'nn_of_tau')} of the mean "
            f"force tau (surge / sway / yaw, Ex. 1; Ex. 2 {_dofs(p2, 'nn_of_tau')}), against "
            f"{_dofs(p1, 'robust_of_tau')} for h_r (Ex. 2 {_dofs(p2, 'robust_of_tau')}) and "
            f"{_dofs(p1, 'damping_of_tau')} for the backstepping term -K2 z2 (Ex. 2 "
            f"{_dofs(p2, 'damping_of_tau')}; -J^T z1 at most {100 * coupling:.2g}%). The largest part of "
            f"the mean force comes from {_largest(p1)} (Ex. 1) and {_largest(p2)} (Ex. 2); the network's "
            f"term correlates with -d after settling by {_corrs(p1)} (Ex. 1). The baseline's network "
            f"supplies {_dofs(b1, 'nn_of_tau')} (Ex. 1), the largest part coming from {_largest(b1)} "
            "(network_share.md; a fraction is large when that DOF's mean force is near zero).")


def section(rows: dict[str, list[dict]]) -> list[str]:
    """report.md's network-share section: the table (after settling) and :func:`bias_sentence`."""
    return ["## The network's share of tau (eq. 23)", "",
            "tau recomputed term by term from the logged signals (`dpexp.apps.report.law_terms`; the terms "
            "sum to /tau): the share of the force effort mean|term| / sum mean|terms| (noise in the "
            "law's input shows in -K2 z2), the mean as a fraction of the mean tau, the NN term's "
            "variation and correlation with -d, and the basis outputs' std/mean over time. Whole-run rows "
            "are in `network_share.csv`.", "", markdown(rows), bias_sentence(rows), ""]


def write(out: Path, runs: dict[str, list], rows: dict[str, list[dict]] | None = None
          ) -> tuple[list[Path], list[str]]:
    """network_share.csv and network_share.md (``rows``: :func:`compute` of ``runs``, if the caller has
    it); return the files and report.md's section."""
    out = Path(out)
    rows = compute(runs) if rows is None else rows
    text = "## The network's share of tau (eq. 23), after settling\n\n" + markdown(rows) + "\n" \
        + bias_sentence(rows) + "\n"
    md = atomic_write(out / "network_share.md", lambda tmp: tmp.write_text(text))
    return [write_csv(out / "network_share.csv", rows), md], section(rows)
