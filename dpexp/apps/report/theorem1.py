"""Theorem 1 of Hu, Du & Krstic (2019) evaluated along a run: V2a (eq. 27), mu and C (eqs. 29-31), the
bound on V2a (eq. 32) and the ultimate bound on ||z1|| (eq. 33), from the run file's logged signals.

Choices (every one computable from the run file; README, Report):

- Ideal weights theta*_i = 0, so theta~_i = theta_i and the sigma_i ||theta*_i||^2 / 2 term of C is 0.
- Norms are Euclidean over (surge, sway, yaw) in SI units (N, N, N m mixed, as the paper's ||z2||, ||d||).
- delta = d* + eps* + c* (eq. 21): d* = max_t ||d(t)|| of ``/disturbance``; eps* = max_t ||D nu + M
  alpha1_dot||, the whole unknown function the network should learn (with theta* = 0 it is all
  approximation error; M, D the plant's, from the run's attributes); c* = max_t ||[theta_i^T beta]||, the
  network's output, which bounds what the adaptation does not cancel while a DOF's weights are frozen in
  the dead zone (eq. 26). A sup over 0.5 s samples; the sum of three sups leaves a margin between samples.
- mu = min{lambda_min(K1), lambda_min(K2 M^-1), min_i sigma_i Gamma_i / 2, gamma1 gamma2 / 2} (eq. 29),
  C = rho + gamma2 delta^2 / 2 + C_dz (eq. 31) with C_dz = mu sum_i max_t ||theta_i||^2 / Gamma_i: a
  frozen DOF has no sigma-leakage term, so its weight energy enters C (the paper's "theta~ frozen" case).
- z1, z2 are the true low-frequency state's (the theorem's variables). With ideal sensors they are what
  the law saw and the inequality is proven; with the paper's sensors it is only observed.
- The baseline (eqs. 36-37; no h_r, no delta~ in V) gets the same construction with Young's inequality
  z2' g <= z2' K2 z2 / 2 + delta^2 / (2 min K2): mu = min{lambda_min(K1), lambda_min(K2 M^-1) / 2,
  min_i sigma_i Gamma_i / 2}, C = delta^2 / (2 min K2), delta = d* + eps*.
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

COLUMNS = ("case", "law", "example", "mu", "mu_by", "C", "V2a0", "bound_z1", "bound_z1_paper", "d_star",
           "eps_star", "c_star", "delta", "C_rho", "C_delta", "C_dz", "V2a_end", "bound_end", "max_ratio",
           "holds", "mu_slack", "mu_next", "bound_z1_next", "z1_end", "target_z1", "gamma1_needed",
           "rho_needed", "K2_needed", "sigma_gamma_needed")
TARGET_Z1 = 3.0  # m: the settling band (Table 1), the ultimate bound a meaningful gain set should give


def sup_norm(x: np.ndarray) -> float:
    """max_t ||x(t)|| (Euclidean over the last axis)."""
    return float(np.linalg.norm(x, axis=1).max())


def constants(run: RunResult, dec: dict | None = None) -> dict[str, float]:
    """d*, eps*, c*, delta (eq. 21), the mu terms and mu (eq. 29), C and its parts (eq. 31).

    Parameters
    ----------
    run : RunResult
        A run of the proposed law or of the baseline.
    dec : dict, optional
        :func:`dpexp.apps.report.law_terms.decompose` of ``run`` with ``state="true"``.
    """
    p = lt.law_params(run)
    dec = lt.decompose(run, "true") if dec is None else dec
    M, D = lt.ship_matrix(run, "M"), lt.ship_matrix(run, "D")
    nu = np.asarray(run.signals["nu"], float)
    out = {"d_star": sup_norm(np.asarray(run.signals["disturbance"], float)),
           "eps_star": sup_norm(nu @ D.T + dec["alpha1_dot"] @ M.T),
           "c_star": sup_norm(lt.decompose(run)["nn"]) if p.robust else 0.0}
    out["delta"] = out["d_star"] + out["eps_star"] + out["c_star"]
    k2m = float(np.linalg.eigvals(np.diag(p.K2) @ np.linalg.inv(M)).real.min())
    terms = {"K1": float(p.K1.min()), "K2 M^-1": k2m if p.robust else k2m / 2.0}
    terms.update({f"sigma_{i + 1} Gamma_{i + 1} / 2": float(p.sigma[i] * p.Gamma[i] / 2.0) for i in range(3)})
    if p.robust:
        terms["gamma1 gamma2 / 2"] = p.gamma1 * p.gamma2 / 2.0
    ranked = sorted(terms, key=terms.get)
    out["mu_by"], out["mu"] = ranked[0], terms[ranked[0]]
    out["mu_next"] = terms[ranked[1]]  # mu if the limiting term were raised to the next one
    mu = out["mu"]
    if p.robust:
        peak = np.max(np.sum(dec["theta"] ** 2, axis=2), axis=0)  # max_t ||theta_i||^2 per DOF
        out.update(C_rho=p.rho, C_delta=p.gamma2 * out["delta"] ** 2 / 2.0,
                   C_dz=float(mu * np.sum(peak / p.Gamma)))
    else:
        out.update(C_rho=0.0, C_delta=out["delta"] ** 2 / (2.0 * float(p.K2.min())), C_dz=0.0)
    out["C"] = out["C_rho"] + out["C_delta"] + out["C_dz"]
    return out


def lyapunov(run: RunResult, dec: dict | None = None, delta: float | None = None) -> np.ndarray:
    """V2a(t) of eq. 27 per sample: z1'z1/2 + z2'M z2/2 + sum_i theta~_i' Gamma_i^-1 theta~_i / 2 +
    delta~^2 / (2 gamma1), with theta* = 0 and delta~ = delta - delta_hat (no delta~ term for the
    baseline); ``delta`` defaults to :func:`constants`' value."""
    p = lt.law_params(run)
    dec = lt.decompose(run, "true") if dec is None else dec
    M = lt.ship_matrix(run, "M")
    z1, z2 = dec["z1"], dec["z2"]
    v = 0.5 * np.sum(z1 * z1, axis=1) + 0.5 * np.einsum("ni,ij,nj->n", z2, M, z2)
    v += 0.5 * np.sum(np.sum(dec["theta"] ** 2, axis=2) / p.Gamma, axis=1)
    if p.robust:
        delta = constants(run, dec)["delta"] if delta is None else delta
        v += (delta - dec["delta_hat"]) ** 2 / (2.0 * p.gamma1)
    return v


def bound(t: np.ndarray, v0: float, mu: float, c: float) -> np.ndarray:
    """The right side of eq. 32: C/(2 mu) + (V2a(0) - C/(2 mu)) exp(-2 mu t)."""
    floor = c / (2.0 * mu)
    return floor + (v0 - floor) * np.exp(-2.0 * mu * (t - t[0]))


def slack(t: np.ndarray, v: np.ndarray, mu: float, c: float, top: float = 1e8) -> float:
    """The largest factor f <= ``top`` such that V2a(t) <= eq. 32's bound with f mu at every sample
    (bisection in log f; 1 would mean no slack, below 1 that the inequality fails with mu itself)."""
    def ok(f: float) -> bool:
        return bool(np.all(v <= bound(t, float(v[0]), f * mu, c) * (1.0 + 1e-12)))

    lo, hi = 1e-8, top
    if ok(hi):
        return hi
    for _ in range(60):
        mid = math.sqrt(lo * hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    return lo


def needed(k: dict[str, float], run: RunResult, target: float = TARGET_Z1) -> dict[str, float]:
    """Gains that make eq. 33's ultimate bound sqrt(C/mu) equal ``target`` (m) with mu = lambda_min(K1):
    sigma_i Gamma_i >= 2 lambda_min(K1) and, for the proposed law, gamma1 gamma2 = 2 lambda_min(K1),
    rho = lambda_min(K1) target^2 / 2, gamma1 = 2 delta^2 / target^2 (then C = lambda_min(K1) target^2);
    for the baseline min K2 = delta^2 / (2 lambda_min(K1) target^2) (C = delta^2 / (2 min K2))."""
    p = lt.law_params(run)
    lam, nan = float(p.K1.min()), math.nan
    robust = {"gamma1_needed": 2.0 * k["delta"] ** 2 / target**2, "rho_needed": lam * target**2 / 2.0,
              "K2_needed": nan}
    plain = {"gamma1_needed": nan, "rho_needed": nan, "K2_needed": k["delta"] ** 2 / (2.0 * lam * target**2)}
    return {"target_z1": target, "sigma_gamma_needed": 2.0 * lam, **(robust if p.robust else plain)}


def row(run: RunResult, mu_factor: float = 1.0) -> tuple[dict, np.ndarray, np.ndarray]:
    """One case's Theorem 1 numbers, V2a(t) and the eq. 32 bound(t). ``mu_factor`` multiplies mu (a
    test shows a wrong mu is caught)."""
    dec = lt.decompose(run, "true")
    k = constants(run, dec)
    k["mu"] *= mu_factor
    t = np.asarray(run.signals["time"], float)
    v = lyapunov(run, dec, k["delta"])
    b = bound(t, float(v[0]), k["mu"], k["C"])
    k.update(V2a0=float(v[0]), bound_z1=math.sqrt(k["C"] / k["mu"]), bound_z1_paper=k["C"] / k["mu"],
             bound_z1_next=math.sqrt(k["C"] / k["mu_next"]), mu_slack=slack(t, v, k["mu"], k["C"]),
             V2a_end=float(v[-1]), bound_end=float(b[-1]),
             max_ratio=float((v[1:] / b[1:]).max()) if v.size > 1 else math.nan,
             holds=bool(np.all(v <= b * (1.0 + 1e-12))), z1_end=float(np.linalg.norm(dec["z1"][-1])))
    k.update(needed(k, run))
    return k, v, b


def _cell(x) -> str:
    return f"{x:.6g}" if isinstance(x, float) else str(x)


def write_csv(path: Path, rows: dict[str, dict]) -> Path:
    """theorem1.csv, a line per case (:data:`COLUMNS`), atomically."""
    def write(tmp: Path) -> None:
        with open(tmp, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(COLUMNS)
            for key, r in rows.items():
                c = cs.case_by_key(key)
                w.writerow([key, c.law, c.example, *(_cell(r[name]) for name in COLUMNS[3:])])
    return atomic_write(path, write)


def _draw(curves: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]], rows: dict[str, dict]):
    """fig_theorem1: V2a(t) and the eq. 32 bound per case (log scale), the bound's limit C/(2 mu) in the
    titles (called inside :func:`dpexp.apps.report.style.journal`)."""
    from dpexp.apps.report import style
    from dpexp.apps.report.figures import LAW_LABELS

    fig, axes = style.pyplot().subplots(2, 2, figsize=style.figsize(2, 4.6), layout="constrained",
                                        sharex=True)
    for ax, (key, (t, v, b)) in zip(axes.ravel(), curves.items(), strict=False):
        ax.semilogy(t, v, label=r"$V_{2a}(t)$ (eq. 27)")
        ax.semilogy(t, b, "--", label="bound (eq. 32)")
        r = rows[key]
        case = cs.case_by_key(key)
        ax.set_title(f"{LAW_LABELS[case.law]}, Ex. {case.example}: "
                     f"$C/(2\\mu)$ = {r['C'] / (2 * r['mu']):.3g}, "
                     f"$\\sqrt{{C/\\mu}}$ = {r['bound_z1'] / 1e3:.3g} km")
        ax.set_xlabel("time $t$ (s)")
        ax.grid(True, which="both", alpha=0.3)
    axes[0, 0].legend()
    style.suptitle(fig, r"Theorem 1: $V_{2a}(t)$ against its bound ($\theta^* = 0$, "
                   r"$\delta = d^* + \varepsilon^* + c^*$)")
    return fig


def compute(runs: dict[str, list]) -> tuple[dict[str, dict], dict]:
    """Per paper case (seed 0): the row of :func:`row` and the curves (t, V2a, bound)."""
    rows, curves = {}, {}
    for c in cs.CASES:
        run = runs[c.key][0]
        rows[c.key], v, b = row(run)
        curves[c.key] = (np.asarray(run.signals["time"], float), v, b)
    return rows, curves


def markdown(rows: dict[str, dict]) -> str:
    """theorem1.md's table: per case mu, C, V2a(0), the ultimate bound, whether eq. 32 held."""
    lines = ["| case | mu (1/s) | set by | C | V2a(0) | sqrt(C/mu) (m) | C/mu (paper's eq. 33) | d* | eps* "
             "| c* | eq. 32 held | mu slack | ‖z1(T)‖ (m) |", "|" + "---|" * 13]
    for key, r in rows.items():
        lines.append(f"| {cs.case_by_key(key).label} | {r['mu']:.3g} | {r['mu_by']} | {r['C']:.4g} "
                     f"| {r['V2a0']:.4g} | {r['bound_z1']:.4g} | {r['bound_z1_paper']:.3g} "
                     f"| {r['d_star']:.4g} | {r['eps_star']:.4g} | {r['c_star']:.4g} "
                     f"| {'yes' if r['holds'] else 'NO'} | {r['mu_slack']:.3g} | {r['z1_end']:.3g} |")
    return "\n".join(lines) + "\n"


def _worth(r: dict) -> str:
    """What the bound is worth for the printed gains (Example 1's row)."""
    return ("For the runs' gains (the printed ones unless overridden) the bound is worth nothing as a "
            f"position guarantee: mu = {r['mu']:.3g} 1/s is set by {r['mu_by']} (Example 1), the time "
            f"constant 1/(2 mu) is {1 / (2 * r['mu']):.3g} s, "
            f"and the ultimate bound sqrt(C/mu) on ‖z1‖ is {r['bound_z1'] / 1e3:.3g} km (the paper's C/mu "
            f"would be {r['bound_z1_paper']:.3g}), while the run ends at ‖z1‖ = {r['z1_end']:.3g} m. "
            f"Raising only the limiting term gives mu = {r['mu_next']:.3g} 1/s and still "
            f"{r['bound_z1_next'] / 1e3:.3g} km: C is gamma2 delta^2 / 2 = {r['C_delta']:.4g} plus "
            f"rho = {r['C_rho']:.4g} (plus C_dz = {r['C_dz']:.3g}), and delta = {r['delta']:.4g} is mostly "
            f"eps* = {r['eps_star']:.4g} (D nu + M alpha1_dot, its yaw moment in the first seconds).")


def _gains(r: dict) -> str:
    """Which gains would make the bound meaningful (:func:`needed`)."""
    return (f"A bound of {r['target_z1']:g} m (the settling band) needs mu = lambda_min(K1): "
            f"sigma_i Gamma_i >= {r['sigma_gamma_needed']:.3g} in every DOF, gamma1 gamma2 = "
            f"{r['sigma_gamma_needed']:.3g}, rho <= {r['rho_needed']:.3g} (the run's {r['C_rho']:.3g}) "
            f"and gamma1 >= {r['gamma1_needed']:.3g}: with mu <= gamma1 gamma2 / 2 the term "
            "gamma2 delta^2 / 2 alone keeps sqrt(C/mu) >= delta / sqrt(gamma1). Such gains are not a "
            "tuning anyone would run (delta_hat_dot = gamma1 ‖z2‖); the theorem shows boundedness, not "
            "the accuracy seen in the runs.")


def section(rows: dict[str, dict]) -> list[str]:
    """report.md's Theorem 1 section: the table and what the bound is worth for the printed gains."""
    held = all(r["holds"] for r in rows.values())
    slack = (("The inequality V2a(t) <= bound(t) held at every sample in every case" if held else
              "WARNING: the inequality V2a(t) <= bound(t) failed in a case (eq. 32 held: NO)")
             + "; 'mu slack' is the largest factor on mu for which it still holds along the run. With the "
             "paper's sensors z1, z2 of the true state differ from what the law saw, so there it is an "
             "observation, not the theorem (a test checks it with ideal sensors).")
    return ["## Theorem 1 (eqs. 27-33) along the runs", "",
            "Choices: theta* = 0; delta = d* + eps* + c* (eq. 21) with d* = max ‖d‖, "
            "eps* = max ‖D nu + M alpha1_dot‖, c* = max ‖Theta^T beta‖ (sups over the run's samples, "
            "Euclidean norms in SI); C = rho + gamma2 delta^2 / 2 + C_dz (frozen weights); the baseline by "
            "Young's inequality on z2' g (`dpexp.apps.report.theorem1`). Files: `theorem1.csv`, "
            "`fig_theorem1.png`.", "", markdown(rows), _worth(rows["proposed_example1"]), "",
            _gains(rows["proposed_example1"]), "", slack, ""]


def write(out: Path, runs: dict[str, list], computed: tuple[dict, dict] | None = None
          ) -> tuple[list[Path], list[str]]:
    """theorem1.csv, theorem1.md and fig_theorem1.png/.pdf (``computed``: :func:`compute` of ``runs``, if
    the caller has it); return the files and report.md's section."""
    from dpexp.apps.report.style import write_png_pdf

    out = Path(out)
    rows, curves = compute(runs) if computed is None else computed
    files = [write_csv(out / "theorem1.csv", rows)]
    text = "## Theorem 1 (eqs. 27-33)\n\n" + markdown(rows)
    files.append(atomic_write(out / "theorem1.md", lambda tmp: tmp.write_text(text)))
    inputs = [cs.run_dir(out, c, 0) / "run.h5" for c in cs.CASES]
    inputs = inputs if all(p.is_file() for p in inputs) else []  # runs not on disk: always drawn
    files += write_png_pdf(out, "fig_theorem1", lambda: _draw(curves, rows), inputs, __file__)
    return files, section(rows)
