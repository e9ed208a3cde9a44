"""The report's thruster section: its files (the table of :mod:`dpexp.apps.report.thrusters`, the figure of
:mod:`dpexp.apps.report.thruster_figure`) and its report.md lines, with notes in numbers from the run
files: the stored ``/metrics`` (through the table's cells) and the logged ``/tau``,
``/actuators/tau_applied``, ``/actuators/saturated``, ``/controller/theta`` and ``/controller/delta_hat``.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from dpexp.apps.report import cases as cs
from dpexp.apps.report import industrial as ind
from dpexp.apps.report.table1 import Cell, ours_text
from dpexp.apps.report.thruster_figure import WINDOW, write_thruster_figure
from dpexp.apps.report.thrusters import (
    ACTUATORS,
    CASES,
    FIGURE_CASE,
    WEAK_SCALE,
    R,
    full_size,
    ideal,
    scale_of,
    write_tables,
)

DOF_UNITS = (("surge force", 1e-3, "kN"), ("sway force", 1e-3, "kN"), ("yaw moment", 1e-6, "MN m"))
WRONG = 0.05  # a force of the wrong sign is said when it exceeds this share of the command's peak


def facts(run) -> dict[str, object]:
    """What the notes read from one thruster run's logged signals (0.5 s samples, SI).

    Returns
    -------
    dict
        ``sat_first``, ``sat_last``: first and last time a thrust limit was active (s; NaN if never);
        ``tau``: largest |tau| per DOF; ``early``: the share of the integral of
        |tau - u| per DOF accrued in the first :data:`WINDOW` s; ``opposite``: per DOF, the last time u
        had the opposite sign of a tau above 10 % of its peak (s; -1 if never); ``wrong``: the largest |u|
        of such a sample per DOF.
    """
    s = run.signals
    t, tau, u = s["time"], s["tau"], s["actuators/tau_applied"]
    sat = t[s["actuators/saturated"] > 0]
    gap = np.abs(tau - u)
    cum = np.concatenate([np.zeros((1, 3)), np.cumsum(0.5 * (gap[1:] + gap[:-1]) * np.diff(t)[:, None], 0)])
    k = min(int(np.searchsorted(t, WINDOW)), t.size - 1)
    wrong = (np.abs(tau) > 0.1 * np.abs(tau).max(axis=0)) & (np.sign(u) * np.sign(tau) < 0)
    return {"sat_first": float(sat[0]) if sat.size else math.nan,
            "sat_last": float(sat[-1]) if sat.size else math.nan,
            "tau": np.abs(tau).max(axis=0),
            "early": cum[k] / np.maximum(cum[-1], 1e-300),
            "opposite": np.array([t[wrong[:, i]][-1] if wrong[:, i].any() else -1.0 for i in range(3)]),
            "wrong": np.array([np.abs(u[wrong[:, i], i]).max() if wrong[:, i].any() else 0.0
                               for i in range(3)])}


def weights(run) -> dict[str, float]:
    """||Theta|| at the end and at :data:`WINDOW` s (N, from /controller/theta), delta_hat at the end
    and its largest value (N, /controller/delta_hat); NaN for what the run does not log."""
    s = run.signals
    t, th, dh = s["time"], s.get("controller/theta"), s.get("controller/delta_hat")
    norm = np.linalg.norm(th.reshape(t.size, -1), axis=1) if th is not None else np.full(t.size, math.nan)
    k = min(int(np.searchsorted(t, WINDOW)), t.size - 1)
    return {"theta": float(norm[-1]), "theta_window": float(norm[k]),
            "delta": float(dh[-1]) if dh is not None else math.nan,
            "delta_peak": float(dh.max()) if dh is not None else math.nan}


def _t(cell: Cell) -> str:
    """A settling time (s) as the tables write it ('never' if it did not settle)."""
    return ours_text(R["settling_time"], cell)


def _name(case: cs.Case) -> str:
    size = "" if scale_of(case) == 1.0 else f", thrusters x{scale_of(case):g}"
    return f"{ind.LAW_LABELS[case.law]}, Ex. {case.example}{size}"


def _sat(cell: Cell, f: dict) -> str:
    """'p % of the run (a-b s)': the saturated share and window."""
    text = f"{ours_text(R['saturation_fraction'], cell)} % of the run"
    return text + (f" ({f['sat_first']:.1f}-{f['sat_last']:.1f} s)" if math.isfinite(f["sat_first"]) else "")


def _full_note(cells: dict[str, dict[str, Cell]], f: dict[str, dict]) -> str:
    """Full-size thrusters: which cases saturate, and settling against the ideal actuator."""
    full = [c for c in CASES if scale_of(c) == 1.0]
    sat = [c for c in full if cells[c.key]["saturation_fraction"].mean > 0]
    said = "; ".join(f"{_name(c)} {_sat(cells[c.key]['saturation_fraction'], f[c.key])}" for c in sat)
    ts = [(cells[c.key]["ideal_settling_time"], cells[c.key]["settling_time"]) for c in full]
    d = [b.mean - a.mean for a, b in ts if math.isfinite(a.mean) and math.isfinite(b.mean)]
    same = all((a.n_nan == 0) == (b.n_nan == 0) for a, b in ts)
    text = f"Full-size thrusters: {len(sat)} of {len(full)} cases reach a thrust limit" + (
        f": {said}" if sat else "") + ". Settling time, ideal actuator → thrusters: "
    text += "; ".join(f"{_name(c)} {_t(a)} → {_t(b)}" for c, (a, b) in zip(full, ts, strict=True))
    text += f" s (largest change {max(d, key=abs):+.1f} s)" if d else " s"
    return text + ("; the same cases settle as with the ideal actuator." if same else
                   "; WARNING: not the same cases settle as with the ideal actuator.")


def _g(x: float) -> str:
    """Three significant digits, without an exponent for values up to 1e6."""
    return f"{x:.0f}" if abs(x) >= 100 else f"{x:.3g}"


def _lag_note(f: dict[str, dict], runs: dict[str, list]) -> str:
    """The allocation error without saturation: the approach's lag, and a force of the wrong sign."""
    from omegaconf import OmegaConf

    early = np.array([f[c.key]["early"] for c in CASES])
    text = (f"Allocation error: {100 * early.min():.0f}-{100 * early.max():.0f} % of each case's ∫|τ-u|dt "
            f"(per DOF, from the logged /tau and /actuators/tau_applied) accrues in the first {WINDOW:g} s, "
            "the approach, when the propellers (speed lag T_n, from rest) and the azimuths trail the "
            "command, saturated or not")
    for c in (c for c in CASES if (f[c.key]["wrong"] > WRONG * f[c.key]["tau"]).any()):
        th = OmegaConf.create(runs[c.key][0].config).ship.thrusters
        rates = sorted({float(x.rate) for x in th if x.type == "azimuth"})
        dof = int(np.argmax(f[c.key]["wrong"] / np.maximum(f[c.key]["tau"], 1e-300)))
        name, k, unit = DOF_UNITS[dof]
        why = f" (its azimuths start at 0 deg and turn at {rates[0]:g} deg/s)" if rates else ""
        text += (f"; {_name(c)}: the applied {name} has the opposite sign of the command until "
                 f"{f[c.key]['opposite'][dof]:.1f} s{why}, up to {_g(f[c.key]['wrong'][dof] * k)} {unit} "
                 f"(largest |τ| {_g(f[c.key]['tau'][dof] * k)} {unit})")
    return text + "."


def _weak_note(cells: dict[str, dict[str, Cell]], f: dict[str, dict]) -> str:
    """The weak vessel: saturation, settling (ideal, full size, weak) and power per law."""
    weak = [c for c in CASES if scale_of(c) != 1.0]
    parts = []
    for c in weak:
        w, full = cells[c.key], cells[full_size(c).key]
        ratio = w["mean_power"].mean / full["mean_power"].mean
        parts.append(f"{ind.LAW_LABELS[c.law]} saturated {_sat(w['saturation_fraction'], f[c.key])}, "
                     f"settling {_t(w['ideal_settling_time'])} (ideal) / {_t(full['settling_time'])} (full "
                     f"size) / {_t(w['settling_time'])} s (x{scale_of(c):g}), mean power "
                     f"{full['mean_power'].mean:.1f} → {w['mean_power'].mean:.1f} kW (x{ratio:.2f}), peak "
                     f"{full['peak_power'].mean:.2f} → {w['peak_power'].mean:.2f} MW")
    never = [_name(c) for c in weak if cells[c.key]["settling_time"].n_nan]
    return (f"Weak vessel (actuators.thrust_scale={WEAK_SCALE:g}, Ex. 1): " + "; ".join(parts) + ". "
            + (f"WARNING: never settled: {', '.join(never)}. " if never else "Every law still settles. ")
            + "A propeller of thrust_scale s has D ∝ s^(1/4) (K = ρ D⁴ K_T) and gives a thrust at a speed "
            f"∝ s^(-1/2), so its power for the same thrust goes as s^(-1/4): x{WEAK_SCALE ** -0.25:.2f} at "
            f"s = {WEAK_SCALE:g}.")


def _chain(runs: dict[str, list], law: str, ex: int) -> list[tuple[str, dict[str, float]]]:
    """(name, :func:`weights`) of one law and example: ideal actuator, then each thruster case."""
    cases = [c for c in CASES if c.law == law and c.example == ex]
    return [("ideal", weights(runs[ideal(cases[0]).key][0])),
            *((f"x{scale_of(c):g}", weights(runs[c.key][0])) for c in cases)]


def _pct(x: float, ref: float) -> str:
    """'x (+p %)': a value and its change against ``ref``."""
    return f"{x:.1f}" + (f" ({100 * (x / ref - 1):+.0f} %)" if ref and math.isfinite(ref) else "")


def _nn_note(runs: dict[str, list]) -> str:
    """The NN laws' weights and delta_hat: ideal actuator, full-size thrusters, the weak vessel."""
    th, dh, held, moving = [], [], [], []
    for law in ("proposed", "baseline"):
        for ex in (1, 2):
            ws = _chain(runs, law, ex)
            ref = ws[0][1]
            th.append(f"{ind.LAW_LABELS[law]}, Ex. {ex} " + " → ".join(_pct(w["theta"], ref["theta"]) if i
                                                                      else f"{w['theta']:.1f}"
                                                                      for i, (_, w) in enumerate(ws))
                      + f" N ({' → '.join(n for n, _ in ws)}; at {WINDOW:g} s "
                      + ", ".join(f"{100 * w['theta_window'] / w['theta']:.0f} %" for _, w in ws) + " of it)")
            (held if all(w["theta_window"] >= 0.99 * w["theta"] for _, w in ws) else moving).append(
                f"{ind.LAW_LABELS[law]}, Ex. {ex}")
            if law == "proposed":
                dh.append(f"Ex. {ex} " + " → ".join(f"{w['delta'] / 1e3:.2f} / {w['delta_peak'] / 1e3:.2f}"
                                                     for _, w in ws) + " kN")
    return ("NN laws under the thrusters' lag and limits (their equations are the paper's: no anti-windup, "
            "the weights and δ̂ adapt on the error whatever the thrusters deliver, while the PID's "
            "integral tracks the applied force, controller.anti_windup: applied): final ‖Θ‖ "
            "(/controller/theta; ideal actuator → "
            f"thrusters, full size and x{WEAK_SCALE:g}, change against the ideal actuator): " + "; ".join(th)
            + ". The proposed law's δ̂ (/controller/delta_hat, final / largest): " + "; ".join(dh) + ". "
            + (f"Where ‖Θ‖ has its final value by {WINDOW:g} s ({', '.join(held)}) the extra weight was "
               "learnt in the approach, while the applied force lagged or was capped and the error stayed "
               "larger, and it is kept (the proposed law's dead zone holds the weights once the error is "
               "small); " if held else "")
            + (f"elsewhere ({', '.join(moving)}) the weights are still moving after {WINDOW:g} s, so the "
               "change also holds what they learn later." if moving else ""))


def _settling_note(cells: dict[str, dict[str, Cell]], runs: dict[str, list]) -> str | None:
    """What sets a settling time that moved by more than 5 % against the ideal actuator."""
    from dpexp.apps.report.figures import settled_by

    parts = []
    for c in CASES:
        a, b = cells[c.key]["ideal_settling_time"].mean, cells[c.key]["settling_time"].mean
        if not (math.isfinite(a) and math.isfinite(b)) or abs(b - a) <= 0.05 * a:
            continue
        why = []
        for case, what in ((ideal(c), "ideal actuator"), (c, "thrusters")):
            ax, t, peak = settled_by(runs[case.key][0])
            unit = "deg" if ax == "yaw" else "m"
            why.append(f"{ax} outside its band until {t:.1f} s, peak {peak:.2f} {unit} after first entering "
                       f"it ({what})" if ax else f"never settled ({what})")
        parts.append(f"{_name(c)} {a:.1f} → {b:.1f} s: " + "; ".join(why))
    if not parts:
        return None
    return ("Settling times that moved by more than 5 % against the ideal actuator, and what sets them: "
            + " — ".join(parts) + ". An overshoot grazing the band's edge (3 m, 3 m, 1 deg) moves the "
            "settling time by much more than the motion changes.")


def notes(cells: dict[str, dict[str, Cell]], runs: dict[str, list]) -> list[str]:
    """The thruster section's notes: full size, the allocation error, the weak vessel, the NN laws."""
    f = {c.key: facts(runs[c.key][0]) for c in CASES}
    settling = _settling_note(cells, runs)
    return [_full_note(cells, f), *([settling] if settling else []), _lag_note(f, runs),
            _weak_note(cells, f), _nn_note(runs)]


def section(out: Path, cells: dict[str, dict[str, Cell]], runs: dict[str, list], figure_case: str
            ) -> list[str]:
    """The lines of report.md's thruster section: the cases, the table, the notes, the figure."""
    table = (Path(out) / "thrusters.md").read_text().split("\n", 2)[2]
    lines = ["## Thrusters: do the laws settle, how much do they saturate, what power do they use", "",
             f"Each law with the ship's thrusters (`{' '.join(ACTUATORS)}`; README physics), on its default "
             "feed (proposed and baseline on the paper's signals, the PID on the passive observer), on both "
             "examples, and on Example 1 with every thruster's maximum thrust and thrust coefficient times "
             f"{WEAK_SCALE:g} (`actuators.thrust_scale={WEAK_SCALE:g}`, a weak vessel: of the scales 1, 0.6, "
             "0.5, 0.4, 0.3, 0.2 and 0.1 tried on Example 1 it is the largest at which saturation moves a "
             "settling time by more than 1 s, and every law saturates at it; at full size nothing saturates "
             "on Example 1). Beside each, the same law and feed with the ideal actuator (the comparison's "
             "runs). Same horizon and seeds as Table 1.", "", table,
             "'never': did not settle within the horizon; ! a run ended diverged or failed; saturated: share "
             "of the run with a thrust limit of the allocation active; allocation error: ∫|τ-u|dt with τ "
             "commanded and u applied; power: the thrusters' total shaft power.", "", "Notes:", ""]
    lines += [f"- {t}" for t in notes(cells, runs)]
    lines += ["", f"`fig_thrusters.png`/`.pdf`: commanded against applied force and each thruster's thrust "
              f"against its maximum ({figure_case}, seed 0).", ""]
    return lines


def _title(run, case: cs.Case, cells: dict[str, Cell]) -> str:
    sat = ours_text(R["saturation_fraction"], cells["saturation_fraction"])
    return (f"Thrusters: {case.label} (seed 0; ship {run.attrs.get('ship', '?')}, sea "
            f"{run.attrs.get('sea', '?')}, QP allocation, thrust scale {scale_of(case):g}). Saturated "
            f"{sat} % of the run; settling {ours_text(R['settling_time'], cells['settling_time'])} s "
            f"(ideal actuator {ours_text(R['settling_time'], cells['ideal_settling_time'])} s).")


def write(out: Path, runs: dict[str, list]) -> tuple[list[Path], list[str]]:
    """The thruster comparison's files (thrusters.csv/.md, fig_thrusters.png/.pdf) and its report.md
    section.

    Parameters
    ----------
    out : Path
        The report directory.
    runs : dict
        Per case key, each seed's run (every case of :data:`dpexp.apps.report.thrusters.CASES` and
        their ideal-actuator cases).
    """
    files, cells = write_tables(out, runs)
    case = next(c for c in CASES if c.key == FIGURE_CASE)
    run = runs[FIGURE_CASE][0]
    inputs = [Path(__file__), cs.run_dir(out, case, 0) / "run.h5"]
    files += write_thruster_figure(out, run, _title(run, case, cells[FIGURE_CASE]), inputs)
    return files, section(out, cells, runs, FIGURE_CASE)
