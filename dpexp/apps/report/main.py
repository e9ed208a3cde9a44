"""``dpexp report``: the paper's Table 1 and Figs. (Hu, Du & Krstic 2019) from run files, with honest notes.

Usage::

    dpexp report [report.seeds=N] [report.duration=T] [report.out=DIR] [report.spread.eta0=V] [OVERRIDES]
    dpexp report sweep DIR [--metric NAME] [--out DIR]

The first form runs whatever is missing of the four paper cases, of the comparison's
(:mod:`dpexp.apps.report.industrial`: proposed, baseline and PID, with and without an observer) and of the
thruster cases' (:mod:`dpexp.apps.report.thrusters`: the same laws with the ships' thrusters) into
``report.out`` (default ``runs/report``), reuses the runs that exist (same resolved config), and writes
table1.csv/.md/.tex, comparison.csv/.md, thrusters.csv/.md, fig1/fig2 (PNG and PDF, one PNG per panel),
fig_observer, fig_thrusters, report.md, table1_mc.csv/.md (:mod:`dpexp.apps.report.mc_section`), theorem1,
network_share, claims.md (:mod:`~dpexp.apps.report.claims`) and unknowns.csv with fig_unknowns
(:mod:`~dpexp.apps.report.unknowns`), with the config overrides (:mod:`dpexp.apps.report.overrides`). The
second plots metrics against gains from a sweep's ``metrics.csv``. Exit codes: 0 success, 2 bad input.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

from dpexp.apps.report import cases as cs
from dpexp.apps.report import (
    claims,
    industrial,
    mc_section,
    network_share,
    table1,
    theorem1,
    thruster_section,
    thrusters,
    unknowns_section,
)
from dpexp.apps.report.args import DEFAULT_OUT, USAGE, BadInputError, parse_report_args


def _load(jobs: list[cs.Job], run=cs.execute) -> dict[str, list]:
    """Every job's run file, per case key (seed order). A file that cannot be read (truncated, damaged)
    is said in one line on stderr and run again (``run``) before it is read once more."""
    from dpexp.io.store import RunFileError, load_run

    runs: dict[str, list] = {job.case.key: [] for job in jobs}
    for job in jobs:
        try:
            result = load_run(job.path)
        except RunFileError as err:
            print(f"dpexp report: {err}; running {job.case.key} (seed {job.seed}) again", file=sys.stderr)
            run(job)
            result = load_run(job.path)
        runs[job.case.key].append(result)
    return runs


def _pick(cells, table: str, row: str, case: str) -> table1.Cell:
    return cells[table][row][case]


def _settling_notes(first: dict, cells) -> list[str]:
    """Settling time: the K1 bound (README, known facts) and the kind of each case's result."""
    config = first["proposed_example1"].config
    bound, axes = cs.kinematic_bound(config)
    k1 = ", ".join(f"{v:g}" for v in cs.effective_k1(config))
    gains = "the printed gains" if k1 == "0.012, 0.015, 0.02" else f"K1 = diag({k1})"
    mean = {k: _pick(cells, "table1", "settling_time", k).mean for k in first}
    ts = {k: table1.fmt_value(v, ".1f", True) for k, v in mean.items()}
    excess = [f"{mean[k] - bound:+.1f} s" for k in ("proposed_example1", "baseline_example1")
              if math.isfinite(mean[k])]
    out = [f"Settling time (Example 1): with K1 = diag({k1}) the position error obeys "
           "z1_dot = -K1 z1 + J z2, so x cannot enter the 3 m band from 20 m sooner than "
           f"ln(20/3)/K1_1 = {bound:.1f} s (per axis {', '.join(f'{a:.1f}' for a in axes)} s). The paper's "
           "90 s and 91 s are below that bound and need about twice the printed K1 (README, known facts). "
           f"dpexp gets {ts['proposed_example1']} s and {ts['baseline_example1']} s with {gains}"
           + (f" ({', '.join(excess)} beyond the bound)" if excess else "")
           + (": the difference from the paper is this known inconsistency of the paper, not a dpexp tuning."
              if gains.startswith("the printed") else " (an override; the bound holds for z2 = 0, and z2 "
              "is not 0 during the approach).")]
    kinds = []
    for i, c in enumerate(cs.CASES):
        paper = table1.fmt_value(table1.PAPER_TABLE1["settling_time"][i], "g", True)
        kind = _pick(cells, "table1", "settling_time", c.key).flag == "kind"
        kinds.append(f"{c.label}: dpexp {ts[c.key]}, paper {paper} ({'differs in' if kind else 'same'} kind)")
    out.append("Settling (all cases): " + "; ".join(kinds) + ". Example 2 (semisubmersible) depends on "
               "modelling the paper does not print: M = MRB + A(0) and D = Bv of the MSS WAMIT file (dpexp's "
               "plant has no fluid memory or cross-flow drag), the bias's Markov time constants and "
               "intensity and the wind areas (dpexp choices, see above); README physics expects the semisub "
               "values to differ.")
    return out


def _deviation_notes(cells, diag: dict, duration: float) -> list[str]:
    """Mean deviations: whole run against after settling; the yaw row."""
    closer, total = 0, 0
    for row in table1.ROWS_T1[1:]:
        for c in cs.CASES:
            whole = _pick(cells, "table1", row.key, c.key)
            after = _pick(cells, "table1_settled", row.key + "_settled", c.key)
            if math.isfinite(whole.diff) and math.isfinite(after.diff):
                total += 1
                closer += abs(after.diff) < abs(whole.diff)
    yaw = _pick(cells, "table1_settled", "mean_abs_yaw_settled", "proposed_example1").mean
    return [
        "Mean deviation is not defined in the paper. Table 1 uses mean |e| of the true low-frequency "
        f"error over the whole run [0, {duration:g} s], which includes the approach from "
        "(20 m, 20 m, 10 deg): it grows with a slower approach (the printed K1) and shrinks with a longer "
        "horizon. Table 1b "
        f"averages after the settling time; in {closer} of {total} cells where both exist it is closer to "
        "the paper's value. The paper may have averaged after the transient, but it does not say so.",
        f"Yaw: after settling the true heading error of the proposed law is {yaw:.4f} deg (Ex. 1) against "
        "the paper's 0.2086 deg. The measured heading (noise std 0.1 deg, plus wave-frequency motion when "
        f"waves are on) gives {diag['proposed_example1']['meas_yaw']:.4f} deg after settling (from the "
        "logged signal). Whether the paper averaged the measured heading is not known (a hypothesis).",
    ]


def _weight_note(first: dict, diag: dict) -> str:
    """Weight norms: baseline leakage time constants (from its config) and the growth at the end."""
    from omegaconf import OmegaConf

    ctl = OmegaConf.create(first["baseline_example1"].config).controller
    tcs = ", ".join(f"{1.0 / (s * g):g}" for s, g in zip(ctl.sigma, ctl.Gamma, strict=True))
    g = {k: f"{100 * d['theta_growth']:+.1f}%" for k, d in diag.items()}
    return ("Weights: over the last 20% of the run ||Theta|| of the baseline changed by "
            f"{g['baseline_example1']} (Ex. 1) and {g['baseline_example2']} (Ex. 2); its sigma-leakage time "
            f"constants 1/(sigma_i Gamma_i) are {tcs} s (surge, sway, yaw), of the order of the horizon or "
            "longer, so its weights are still moving. The proposed law's dead zone freezes its weights "
            f"({g['proposed_example1']}, {g['proposed_example2']}). "
            + network_share.bias_sentence(network_share.compute({k: [r] for k, r in first.items()}))
            + " The paper prints no final weight values.")


def _check_note(first: dict, diag: dict) -> str:
    """The /metrics attributes against the logged signals (seed 0): flags edited or foreign files."""
    stored = {k: {a: r.metrics.get("mean_abs_" + a, math.nan) for a in table1.AXES} for k, r in first.items()}
    bad = [f"{k} ({a}: signals {d['sig_' + a]:.4g}, /metrics {stored[k][a]:.4g})"
           for k, d in diag.items() for a in table1.AXES
           if not math.isclose(d["sig_" + a], stored[k][a], rel_tol=0.05)]
    if not bad:
        return ("Check: the /metrics attributes (integrated at every RK4 step) agree with the logged "
                "signals (0.5 s samples) within 5% for seed 0 of every case.")
    return ("WARNING: the /metrics attributes disagree with the logged signals by more than 5% in "
            + "; ".join(bad) + ". The table shows the attributes; the run files may have been edited.")


def _notes(runs: dict[str, list], cells, duration: float) -> list[str]:
    """The notes of report.md: each difference from the paper and its known cause (README, known facts)."""
    from dpexp.apps.report.figures import diagnostics

    first = {c.key: runs[c.key][0] for c in cs.CASES}
    diag = {k: diagnostics(r) for k, r in first.items()}
    return [*_settling_notes(first, cells), *_deviation_notes(cells, diag, duration),
            _weight_note(first, diag), _check_note(first, diag)]


def _why_horizon(duration: float) -> str:
    if duration == cs.DEFAULT_DURATION:
        return (f"{duration:g} s (the default). README physics does not give the paper's horizon; "
                "1000 s is dpexp's sim.duration default, covers the paper's longest finite settling "
                "time (507 s, Ex. 2) about twice, and equals the baseline's surge/sway leakage time "
                "constant 1/(sigma Gamma), so its slow weight growth shows.")
    return f"{duration:g} s, set by report.duration (the default is {cs.DEFAULT_DURATION:g} s)."


def report_markdown(out: Path, files: list[Path], ran: list[cs.Job], runs: dict[str, list], cells,
                    duration: float, seeds: int, comparison: list[str] = (), overrides: tuple[str, ...] = (),
                    total: int | None = None) -> str:
    """report.md: runs, horizon, plant fidelity, modelling choices, the tables, the notes, the
    ``comparison`` section's lines (:func:`dpexp.apps.report.industrial.section`), the files."""
    from datetime import datetime, timezone

    from dpexp._version import __version__

    now = datetime.now(timezone.utc).isoformat(timespec="seconds")
    lines = ["# dpexp report: Hu, Du & Krstic (2019), Table 1 and Figs. A-E", "",
             f"dpexp {__version__}, written {now}. Command: `dpexp report report.seeds={seeds} "
             f"report.duration={duration:g} report.out={out}{''.join(' ' + o for o in overrides)}`.", "",
             "## Runs", "", *mc_section.run_lines(seeds, overrides, _why_horizon(duration)),
             f"- This call ran {len(ran)} of {total or sum(map(len, runs.values()))} runs (Table 1's, the "
             "comparison's, the thruster cases' and the Monte Carlo seeds; the unknowns' in their section) "
             "and reused the rest (a run is reused when its stored resolved config equals the one composed "
             "now).", "",
             "| case | law | directory | status | wave model | created |", "|---|---|---|---|---|---|"]
    for c in cs.CASES:
        r = runs[c.key][0]
        status = ", ".join(x.status for x in runs[c.key])
        lines.append(f"| {c.label} | {cs.LAWS[c.law]} | {c.key}/ | {status} "
                     f"| {r.attrs.get('wave_model', '?')} | {r.attrs.get('created', '?')} |")
    lines += ["", "## Plant fidelity", "", *[f"- Wave model {t}" for t in cs.fidelity(runs)], "",
              "## Modelling choices (read from the stored configs)", ""]
    for ex in (1, 2):
        lines += [f"Example {ex}:", "", *[f"    {t}" for t in cs.modelling_choices(
            runs[f"proposed_example{ex}"][0].config)], ""]
    lines += ["The baseline runs use the same ship, sea, sensors and sim, and the same gains without dead "
              "zone and robust term (eqs. 36-37).", "", (Path(out) / "table1.md").read_text(), "## Notes", ""]
    lines += [f"{i}. {t}" for i, t in enumerate(_notes(runs, cells, duration), 1)]
    lines += ["", *comparison, "## Files", "", *[f"- `{f.name}`" for f in files],
              *[f"- `{k}/run.h5`, `{k}/metrics.json` (seed 0)" for k in runs]]
    if seeds > 1:
        lines.append(f"- the Monte Carlo runs of the four cases, k = 0..{seeds - 1} (section above)")
    return "\n".join(lines) + "\n"


def run_report(out: Path = DEFAULT_OUT, duration: float = cs.DEFAULT_DURATION, seeds: int = 1,
               progress: bool = True, overrides: tuple[str, ...] = (),
               spread: tuple[float, ...] = (0.0, 0.0, 0.0)) -> list[Path]:
    """Run or reuse the four cases, the comparison's (:mod:`dpexp.apps.report.industrial`), the thruster
    cases (:mod:`dpexp.apps.report.thrusters`) and, for ``seeds`` >= 2, the Monte Carlo seeds of the four
    (:mod:`dpexp.apps.report.mc_section`; ``spread``: report.spread.eta0), each with the config
    ``overrides`` (:mod:`dpexp.apps.report.overrides`), then write the tables, the figures and report.md;
    return the files."""
    from dpexp.apps.report import figures

    out = Path(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise BadInputError(f"report.out: cannot create {out} ({err.strerror or err})") from None
    jobs, ran = cs.ensure_runs(out, duration, 1, progress, cases=thrusters.ALL_CASES, extra=tuple(overrides))
    mc = mc_section.run(out, duration, seeds, spread, tuple(overrides), progress)
    runs = _load(jobs)
    metrics = {k: [r.metrics for r in rs] for k, rs in runs.items()}
    statuses = {k: [r.status for r in rs] for k, rs in runs.items()}
    cells = table1.compute(metrics, statuses)
    files = table1.write_tables(out, cells)
    for ex in (1, 2):
        pair = {law: runs[f"{law}_example{ex}"][0] for law in ("proposed", "baseline")}
        inputs = [Path(__file__), *(cs.run_dir(out, cs.case_by_key(f"{law}_example{ex}"), 0) / "run.h5"
                                    for law in pair)]
        more_inputs, bands, info = mc_section.figure_extra(out, mc, ex)
        files += figures.write_figure(out, ex, pair, table1.figure_info(ex, runs, duration) + info,
                                      inputs + more_inputs, bands)
    unk = unknowns_section.run(out, duration, tuple(overrides), progress)
    t1, share = theorem1.compute(runs), network_share.compute(runs)
    evidence = claims.evidence(mc_section.metrics(mc, runs), t1[0], share, unk)
    # each (files, report.md lines): Monte Carlo, Theorem 1 along the runs (eqs. 27-33), the terms of tau
    # (eq. 23), the claims, the unknowns, the industrial comparison, the thrusters
    sections = [mc_section.write(out, mc), theorem1.write(out, runs, t1),
                network_share.write(out, runs, share), claims.write(out, evidence),
                unknowns_section.write(out, unk, duration),
                industrial.write(out, runs, duration), thruster_section.write(out, runs)]
    report = out / "report.md"
    files += [*(f for part, _ in sections for f in part), report]
    lines = [line for _, part in sections for line in part]
    text = report_markdown(out, files, ran + mc.ran, runs, cells, duration, seeds, lines, tuple(overrides),
                           mc.total(jobs))
    report.write_text(text)
    return files


def _sweep(args: list[str]) -> int:
    from dpexp.apps.report import sweep_plots

    if not args or args[0].startswith("-"):
        raise BadInputError("sweep: give the sweep directory: dpexp report sweep DIR [--metric NAME]")
    directory, metric, out = Path(args[0]), None, None
    rest = list(args[1:])
    while rest:
        flag = rest.pop(0)
        if flag not in ("--metric", "--out") or not rest:
            raise BadInputError(f"sweep: '{flag}' is not understood; allowed: --metric NAME, --out DIR")
        value = rest.pop(0)
        metric, out = (value, out) if flag == "--metric" else (metric, Path(value))
    try:
        files = sweep_plots.plot_sweep(directory, metric, out)
    except sweep_plots.SweepInputError as err:
        raise BadInputError(str(err)) from None
    except OSError as err:  # an unusable --out (or DIR/plots)
        where = err.filename or (out if out is not None else directory / "plots")
        raise BadInputError(f"--out: cannot write {where} ({err.strerror or err})") from None
    print("\n".join(str(f) for f in files))
    return 0


def main(args: list[str] | None = None) -> int:
    """Entry point of ``dpexp report`` (``make report``); returns the exit code."""
    args = sys.argv[1:] if args is None else list(args)
    if args and args[0] in ("-h", "--help", "help"):
        print(USAGE, end="")
        return 0
    try:
        if args and args[0] == "sweep":
            return _sweep(args[1:])
        opts = parse_report_args(args)
        files = run_report(opts["out"], opts["duration"], opts["seeds"], progress=sys.stderr.isatty(),
                           overrides=tuple(opts["overrides"]), spread=opts["spread"])
    except BadInputError as err:
        from dpexp.config.suggest import with_hint

        print(f"dpexp report: error: {with_hint(str(err))}", file=sys.stderr)
        return 2
    except OSError as err:  # a fault while writing (disk full, permissions changed underneath)
        where = f"{err.filename}: " if err.filename else ""
        print(f"dpexp report: error: {where}{err.strerror or err}", file=sys.stderr)
        return 1
    print(f"dpexp report: wrote {len(files)} files to {opts['out']}; see {opts['out'] / 'report.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
