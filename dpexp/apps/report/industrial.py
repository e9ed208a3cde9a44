"""The industrial-loop comparison of the report: proposed, baseline and PID laws, each fed the paper's
signals or a passive observer's estimates, on Examples 1 and 2 (12 cases; the paper's four among them).

Feeds (README physics, "What a law is fed"): ``paper``: the sensor chain's filtered eta and the true
low-frequency nu, no observer (the paper's set-up); ``observer``: ``observer=passive`` (Fossen & Strand
1999) with ``controller.position=observer controller.velocity=observer`` (eta_hat, nu_hat). The runs use
the report's run/reuse machinery (:func:`dpexp.apps.report.cases.ensure_runs`): the paper's four cases
are the same directories as Table 1's and are never run twice.

The table (``comparison.csv``/``.md``) reads the metrics stored in ``/metrics`` of each run file
(settling time, mean |e| after settling and over the whole run, control energy integral of tau^2) and
computes the observer's rms estimation errors over the second half of the run from the logged
``/observer/eta_hat`` - ``/eta`` and ``/observer/nu_hat`` - ``/nu``.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from dpexp.apps.report import cases as cs
from dpexp.apps.report.figures import settled_by
from dpexp.apps.report.observer_figure import bias_errors, write_observer_figure
from dpexp.apps.report.table1 import DEG, Cell, Row, aggregate, ours_text, write_case_tables

PAPER_FEED = ("observer=none", "controller.position=filtered", "controller.velocity=true")
OBSERVER_FEED = ("observer=passive", "controller.position=observer", "controller.velocity=observer")
FEED_LABELS = {"paper": "paper's signals (filtered η, true ν)", "observer": "observer (η̂, ν̂)"}
LAW_LABELS = {"proposed": "proposed τ", "baseline": "baseline τ_com", "pid": "PID"}
FIGURE_CASE = "pid_observer_example1"  # the observer figure's case


def _case(law: str, feed: str, example: int) -> cs.Case:
    """One comparison case; the paper's cases are Table 1's own (same key, no feed overrides)."""
    if feed == "paper" and law in ("proposed", "baseline"):
        return cs.case_by_key(f"{law}_example{example}")
    key = f"{law}_example{example}" if feed == "paper" else f"{law}_observer_example{example}"
    label = f"{LAW_LABELS[law]}, {feed}, Ex. {example}"
    return cs.Case(key, law, f"example{example}", label, PAPER_FEED if feed == "paper" else OBSERVER_FEED)


COMPARISON: tuple[cs.Case, ...] = tuple(_case(law, feed, ex) for ex in (1, 2)
                                        for law in ("proposed", "baseline", "pid")
                                        for feed in ("paper", "observer"))
ALL_CASES: tuple[cs.Case, ...] = cs.CASES + tuple(c for c in COMPARISON if c not in cs.CASES)


def feed_of(case: cs.Case) -> str:
    """``observer`` or ``paper``: what the case's law is fed."""
    return "observer" if "observer=passive" in case.feed else "paper"


def label(case: cs.Case) -> str:
    """The case in words: law, feed, example."""
    fed = "the observer" if feed_of(case) == "observer" else "the paper's signals"
    return f"{LAW_LABELS[case.law]} on {fed}, Ex. {case.example}"


DEVIATION_ROWS = (  # mean |e| after settling and over the whole run (also in the thruster table)
    Row("mean_abs_north_settled", "mean dev. north after settling", "m"),
    Row("mean_abs_east_settled", "mean dev. east after settling", "m"),
    Row("mean_abs_yaw_settled", "mean dev. yaw after settling", "deg", DEG),
    Row("mean_abs_north", "mean dev. north whole run", "m"),
    Row("mean_abs_east", "mean dev. east whole run", "m"),
    Row("mean_abs_yaw", "mean dev. yaw whole run", "deg", DEG),
)
ROWS = (
    Row("settling_time", "settling time", "s", 1.0, None, ".1f"),
    *DEVIATION_ROWS,
    Row("control_energy_surge", "control energy ∫τ₁²dt", "N² s", fmt=".3e"),
    Row("control_energy_sway", "control energy ∫τ₂²dt", "N² s", fmt=".3e"),
    Row("control_energy_yaw", "control energy ∫τ₃²dt", "N² m² s", fmt=".3e"),
)
OBS_ROWS = (
    Row("obs_rms_x", "observer rms error x", "mm", 1e3, fmt=".2f"),
    Row("obs_rms_y", "observer rms error y", "mm", 1e3, fmt=".2f"),
    Row("obs_rms_psi", "observer rms error ψ", "deg", DEG, fmt=".4f"),
    Row("obs_rms_u", "observer rms error u", "mm/s", 1e3, fmt=".3f"),
    Row("obs_rms_v", "observer rms error v", "mm/s", 1e3, fmt=".3f"),
    Row("obs_rms_r", "observer rms error r", "deg/s", DEG, fmt=".5f"),
)


def observer_errors(run) -> dict[str, float]:
    """The observer's rms errors over the second half of a run (SI: m, m, rad, m/s, m/s, rad/s), from the
    logged ``/observer/eta_hat`` - ``/eta`` (heading wrapped) and ``/observer/nu_hat`` - ``/nu``; NaN
    for a run without an observer."""
    s = run.signals
    names = [r.key for r in OBS_ROWS]
    if "observer/eta_hat" not in s or "observer/nu_hat" not in s:
        return dict.fromkeys(names, math.nan)
    t = s["time"]
    half = t >= t[0] + 0.5 * (t[-1] - t[0])
    e = s["observer/eta_hat"][half] - s["eta"][half]
    e[:, 2] = np.angle(np.exp(1j * e[:, 2]))
    n = s["observer/nu_hat"][half] - s["nu"][half]
    rms = np.sqrt(np.mean(np.concatenate([e, n], axis=1) ** 2, axis=0))
    return {k: float(v) for k, v in zip(names, rms, strict=True)}


def compute(runs: dict[str, list]) -> dict[str, dict[str, Cell]]:
    """``out[case key][row key]``: mean and std over seeds of every metric (display units).

    Parameters
    ----------
    runs : dict
        Per case key, each seed's :class:`dpexp.io.store.RunResult` (every case of :data:`COMPARISON`).
    """
    out: dict[str, dict[str, Cell]] = {}
    for case in COMPARISON:
        values = [{**r.metrics, **observer_errors(r)} for r in runs[case.key]]
        out[case.key] = {row.key: Cell(*aggregate([v.get(row.key, math.nan) * row.scale for v in values]))
                         for row in ROWS + OBS_ROWS}
    return out


def _status(runs: list) -> str:
    return ", ".join(sorted({r.status for r in runs}))


def write_csv(path: Path, cells: dict[str, dict[str, Cell]], runs: dict[str, list]) -> Path:
    """One line per case; a column per metric (unit in its heading) and its std over seeds."""
    rows = ROWS + OBS_ROWS
    head = ["case", "law", "feed", "example", "status", "n_runs"]
    head += [h for r in rows for h in (f"{r.key} ({r.unit})", f"{r.key}_std ({r.unit})")]
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(head)
        for case in COMPARISON:
            line = [case.key, case.law, feed_of(case), case.example, _status(runs[case.key]),
                    len(runs[case.key])]
            for r in rows:
                c = cells[case.key][r.key]
                never = r.key == "settling_time" and c.n_nan == c.n
                line += ["never" if never else _num(c.mean), _num(c.std)]
            w.writerow(line)
    return path


def _num(x: float) -> str:
    return repr(float(x)) if math.isfinite(x) else ""


def markdown(cells: dict[str, dict[str, Cell]], runs: dict[str, list]) -> str:
    """The comparison as a Markdown table: one line per case; the observer's errors as x / y / ψ."""
    head = ["law", "fed", "Ex.", "status", *[f"{r.label} ({r.unit})" for r in ROWS],
            "observer rms error x / y / ψ, 2nd half (mm, mm, deg)",
            "observer rms error u / v / r, 2nd half (mm/s, mm/s, deg/s)"]
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for case in COMPARISON:
        c = cells[case.key]
        status = _status(runs[case.key])
        texts = [ours_text(r, c[r.key]) for r in ROWS]
        obs = [" / ".join(ours_text(r, c[r.key]) for r in group) for group in (OBS_ROWS[:3], OBS_ROWS[3:])]
        if feed_of(case) == "paper":
            obs = ["—", "—"]
        out.append("| " + " | ".join([LAW_LABELS[case.law], FEED_LABELS[feed_of(case)], str(case.example),
                                      status if status == "ok" else f"{status} !", *texts, *obs]) + " |")
    return "\n".join(out) + "\n"


def write_tables(out: Path, runs: dict[str, list]) -> tuple[list[Path], dict[str, dict[str, Cell]]]:
    """comparison.csv and comparison.md in ``out``; return the files and the cells."""
    return write_case_tables(out, "comparison", "Comparison: proposed, baseline and PID, paper's signals and "
                             "observer feedback", runs, compute, markdown, write_csv)


def _change(row: Row, a: Cell, b: Cell) -> str:
    """'a → b unit (+x %)' for a row, or 'never' / 'n/a' where a value is missing."""
    text = f"{ours_text(row, a)} → {ours_text(row, b)}"
    if math.isfinite(a.mean) and math.isfinite(b.mean):
        text += f" {row.unit}" + (f" ({100 * (b.mean / a.mean - 1):+.0f} %)" if a.mean else "")
    return text


def _pair_note(law: str, ex: int, cells: dict[str, dict[str, Cell]], runs: dict[str, list]) -> str:
    """One law on one example: the observer's feed against the paper's signals, in numbers."""
    p, o = _case(law, "paper", ex), _case(law, "observer", ex)
    cp, co = cells[p.key], cells[o.key]
    parts = [f"settling {_change(ROWS[0], cp['settling_time'], co['settling_time'])}"]
    if cp["mean_abs_north_settled"].n_nan < cp["mean_abs_north_settled"].n:
        parts += [f"mean {ax} deviation after settling {_change(r, cp[r.key], co[r.key])}"
                  for ax, r in (("north", ROWS[1]), ("east", ROWS[2]))]
    for what, r in (("mean north deviation over the run", ROWS[4]), ("surge control energy", ROWS[7])):
        parts.append(f"{what} {_change(r, cp[r.key], co[r.key])}")
    ts = [cp["settling_time"].mean, co["settling_time"].mean]
    if all(map(math.isfinite, ts)) and abs(ts[1] - ts[0]) > 0.2 * min(ts):
        why = [(settled_by(runs[c.key][0]), f) for c, f in ((p, "paper's signals"), (o, "observer"))]
        parts.append("the settling time is set by " + " and ".join(
            f"{ax} on the {f} (outside its band until {t:.1f} s, peak {peak:.2f} "
            f"{'deg' if ax == 'yaw' else 'm'} after first entering it)" for (ax, t, peak), f in why if ax)
            + ": an excursion grazing the band's edge moves it, and with it the window the deviations after "
            "settling average over, so these changes say little about accuracy")
    text = f"{LAW_LABELS[law]}, Ex. {ex}, paper's signals → observer: " + "; ".join(parts)
    bad = [c for c in (p, o) if _status(runs[c.key]) != "ok"]
    if bad:
        text += "; WARNING: " + ", ".join(f"{label(c)} ended {_status(runs[c.key])}" for c in bad)
    return text + "."


def _laws_note(ex: int, cells: dict[str, dict[str, Cell]]) -> str:
    """The three laws side by side on the observer, one example: settling, deviations, energy ratios."""
    laws = list(dict.fromkeys(c.law for c in COMPARISON))
    c = {law: cells[_case(law, "observer", ex).key] for law in laws}
    def each(r: Row) -> str:
        return ", ".join(f"{LAW_LABELS[law]} {ours_text(r, c[law][r.key])}" for law in laws)
    ratio = "; ".join(f"{LAW_LABELS[law]} " + " / ".join(
        f"x{c[law][r.key].mean / c[laws[0]][r.key].mean:.3g}" for r in ROWS[7:]) for law in laws[1:])
    return (f"The laws on the observer, Ex. {ex}: settling (s) {each(ROWS[0])}; mean north deviation after "
            f"settling (m) {each(ROWS[1])}; east (m) {each(ROWS[2])}; control energy surge / sway / yaw "
            f"against the {LAW_LABELS[laws[0]]}: {ratio}.")


def notes(cells: dict[str, dict[str, Cell]], runs: dict[str, list]) -> list[str]:
    """The comparison's notes: each law with and without the observer, failures and observer accuracy."""
    obs = [c for c in COMPARISON if feed_of(c) == "observer"]
    pos = [cells[c.key][k].mean for c in obs for k in ("obs_rms_x", "obs_rms_y")]
    vel = [cells[c.key][k].mean for c in obs for k in ("obs_rms_u", "obs_rms_v")]
    never = [label(c) for c in COMPARISON if cells[c.key]["settling_time"].n_nan]
    ok = sum(_status(runs[c.key]) == "ok" for c in obs)
    same = all((cells[c.key]["settling_time"].n_nan == 0) == (cells[_case(c.law, "paper", c.example).key][
        "settling_time"].n_nan == 0) for c in obs)
    out = [f"Observer: rms position error (x, y; second half) {min(pos):.2f}-{max(pos):.2f} mm and velocity "
           f"error (u, v) {min(vel):.3f}-{max(vel):.3f} mm/s over the {len(obs)} observer cases. It reads "
           "the raw measurement (wave motion and noise); the paper's low-pass and notch are not in front of "
           f"it. {ok} of {len(obs)} observer runs ended ok; " + (
               "the same cases settle on the observer as on the paper's signals." if same else
               "WARNING: the cases that settle on the observer differ from those on the paper's signals."),
           *[_pair_note(law, ex, cells, runs) for law in dict.fromkeys(c.law for c in COMPARISON)
             for ex in (1, 2)], *[_laws_note(ex, cells) for ex in (1, 2)]]
    b = bias_errors(runs[FIGURE_CASE][0])
    out.append(f"Bias estimate ({FIGURE_CASE}, seed 0, second half, north and east): b̂ is "
               f"{b['all_loads'] / 1e3:.2f} kN rms from all loads R(ψ) d and {b['bias'] / 1e3:.2f} kN rms "
               "from the Markov bias alone: it estimates every load the observer's model lacks (wind, wave "
               "drift, current), as Fossen & Strand's b is meant to (fig_observer, right column).")
    if never:
        out.append("Never settled within the horizon (the paper's 3 m, 3 m, 1 deg band): " + "; ".join(never)
                   + ". Their deviations after settling are n/a; the whole-run means are given.")
    return out


def section(out: Path, cells: dict[str, dict[str, Cell]], runs: dict[str, list]) -> list[str]:
    """The lines of report.md's comparison section: the table, the feeds, the notes, the figure."""
    lines = ["## Industrial loop: proposed, baseline and PID, with and without an observer", "",
             "Each law is run on both examples fed either the paper's signals (`observer=none "
             "controller.position=filtered controller.velocity=true`) or a passive observer's estimates "
             f"(`{' '.join(OBSERVER_FEED)}`). Same horizon and seeds as Table 1; the paper's four cases are "
             f"Table 1's runs. {_pid_gains(runs)}", "",
             (Path(out) / "comparison.md").read_text().split("\n", 2)[2],
             "'never': did not settle within the horizon; ! a run ended diverged or failed; n/a: no value "
             "(no settling time, or no observer). Control energy is the integral of τ_i² over the run.", "",
             "Notes:", ""]
    lines += [f"- {t}" for t in notes(cells, runs)]
    lines += ["", f"`fig_observer.png`/`.pdf`: the observer's estimates against the truth ({FIGURE_CASE}, "
              "seed 0).", ""]
    return lines


def _pid_gains(runs: dict[str, list]) -> str:
    """The PID's tuning as stored in its run (conf/controller/pid.yaml's defaults)."""
    from omegaconf import OmegaConf

    c = OmegaConf.create(runs["pid_example1"][0].config).controller
    keys = ("tuning", "omega_n", "zeta", "ki_ratio", "Kp", "Kd", "Ki", "tau_max", "wind_feedforward")
    return "The PID's settings (its config's defaults; SI, omega_n in rad/s): " + ", ".join(
        f"{k} {cs._fmt(c.get(k))}" for k in keys if c.get(k) is not None) + "."


def _title(run, cells: dict[str, Cell], duration: float) -> str:
    case = next(c for c in COMPARISON if c.key == FIGURE_CASE)
    err = [f"{r.label[len('observer rms error '):]} {format(cells[r.key].mean, r.fmt)} {r.unit}"
           for r in OBS_ROWS]
    return (f"Passive observer (Fossen & Strand 1999) against the truth: {case.label} "
            f"(seed 0; ship {run.attrs.get('ship', '?')}, sea {run.attrs.get('sea', '?')}, "
            f"{duration:g} s). RMS errors over the second half: {', '.join(err)}.")


def write(out: Path, runs: dict[str, list], duration: float) -> tuple[list[Path], list[str]]:
    """The comparison's files (comparison.csv/.md, fig_observer.png/.pdf) and its report.md section.

    Parameters
    ----------
    out : Path
        The report directory.
    runs : dict
        Per case key, each seed's run (every case of :data:`COMPARISON`).
    duration : float
        The horizon (s), for the figure's title.
    """
    files, cells = write_tables(out, runs)
    case = next(c for c in COMPARISON if c.key == FIGURE_CASE)
    path = cs.run_dir(out, case, 0) / "run.h5"
    run = runs[FIGURE_CASE][0]
    title = _title(run, cells[FIGURE_CASE], duration)
    files += write_observer_figure(out, run, title, [Path(__file__), path])
    return files, section(out, cells, runs)
