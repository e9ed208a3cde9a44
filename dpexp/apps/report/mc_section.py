"""The report's Monte Carlo part: its runs, the bands of the figures and its section of report.md.

``report.seeds`` = N >= 2 (default :data:`dpexp.apps.report.montecarlo.DEFAULT_SEEDS`) runs the paper's
four cases over seeds 0 .. N-1 (:mod:`dpexp.apps.report.montecarlo`), writes ``table1_mc.csv``/``.md``
(:mod:`dpexp.apps.report.mc_table`) and shades mean +- one std over the seeds in fig1 and fig2
(:mod:`dpexp.apps.report.mc_bands`). ``report.seeds=1`` turns it off (Table 1 alone, as the paper).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from dpexp.apps.report import cases as cs
from dpexp.apps.report import mc_bands, mc_table
from dpexp.apps.report import montecarlo as mc


@dataclass
class MonteCarlo:
    """The Monte Carlo runs of one report: every job, the jobs this call ran, seeds and spread."""

    jobs: list = field(default_factory=list)
    ran: list = field(default_factory=list)
    seeds: int = 1
    spread: tuple[float, ...] = (0.0, 0.0, 0.0)

    @property
    def on(self) -> bool:
        return self.seeds >= 2

    def total(self, jobs: list) -> int:
        """How many runs the report reads: ``jobs`` (seed 0 of every case) and the other seeds'."""
        seed0 = {j.path for j in jobs}
        return len(jobs) + sum(j.path not in seed0 for j in self.jobs)


def run_lines(seeds: int, overrides: tuple[str, ...], horizon: str) -> list[str]:
    """The overrides, horizon and seeds items of report.md's Runs section."""
    used = (", ".join(f"`{o}`" for o in overrides) + " (every case, where it has the key and does not set "
            "it itself)") if overrides else "none"
    mc_part = (f", their shading and the Monte Carlo table over {seeds} seeds of the paper's four cases"
               if seeds > 1 else "; no Monte Carlo part (report.seeds = 1)")
    return [f"- Config overrides: {used}.", f"- Horizon: {horizon}",
            "- Seeds: Table 1, the comparison and the thruster tables are seed 0 (as the paper); the lines "
            f"of the figures are seed 0{mc_part}."]


def run(out: Path, duration: float, seeds: int, spread: tuple[float, ...] = (0.0, 0.0, 0.0),
        extra: tuple[str, ...] = (), progress: bool = False) -> MonteCarlo:
    """Run or reuse the Monte Carlo jobs (nothing for ``seeds`` < 2).

    Parameters
    ----------
    out : Path
        The report directory.
    duration : float
        Horizon (s).
    seeds : int
        ``report.seeds``.
    spread : tuple of float
        ``report.spread.eta0`` (m, m, deg half-widths).
    extra : tuple of str
        The user's config overrides.
    progress : bool
        A progress bar.
    """
    if seeds < 2:
        return MonteCarlo(seeds=seeds, spread=tuple(spread))
    jobs, ran = mc.ensure(out, duration, seeds, tuple(spread), tuple(extra), progress)
    return MonteCarlo(jobs, ran, seeds, tuple(spread))


def figure_extra(out: Path, runs: MonteCarlo, example: int) -> tuple[list[Path], dict | None, list[str]]:
    """For fig<example>: the extra input files (the Monte Carlo runs' stamp), the bands and the info
    box's lines (none of them when the Monte Carlo part is off)."""
    if not runs.on:
        return [], None, []
    bands, n = mc_bands.bands(runs.jobs, example)
    paths = [j.path for j in runs.jobs if j.case.example == example]
    stamp = mc_bands.stamp(out, f"fig{example}", paths, f"{runs.seeds} seeds, spread {runs.spread}")
    return [stamp, *paths], bands, ["", f"shaded: mean ± 1 std over {n} seeds", *_spread_line(runs)]


def _spread_line(runs: MonteCarlo) -> list[str]:
    if not any(runs.spread):
        return []
    return [f"eta0 spread ±({', '.join(f'{v:g}' for v in runs.spread)}) m, m, deg"]


def _notes(lines: list[mc_table.Line]) -> list[str]:
    """The verdicts in numbers: one item per example and metric of Table 1 (not 1b)."""
    out = []
    for ln in lines:
        if ln.row.key.endswith("_settled"):
            continue
        d, f = ln.diff, ln.row.fmt
        if d.n < 2:
            counts = ", ".join(f"{law} {s.n - s.n_nan}/{s.n}" for law, s in (("proposed", ln.proposed),
                                                                             ("baseline", ln.baseline)))
            out.append(f"- Ex. {ln.example}, {ln.row.label}: too few paired seeds (finite values: {counts}): "
                       f"{d.verdict}.")
            continue
        interval = f"[{format(d.lo, '+' + f)}, {format(d.hi, '+' + f)}]"
        mean = format(d.mean, "+" + f)
        out.append(f"- Ex. {ln.example}, {ln.row.label}: proposed − baseline = {mean} {ln.row.unit} "
                   f"{interval} over {d.n} paired seeds: {d.verdict}.")
    return out


def metrics(runs: MonteCarlo, seed0: dict[str, list]) -> dict[str, list[dict[str, float]]]:
    """Per paper case, each seed's /metrics: the Monte Carlo runs' when it is on, else seed 0's
    (``seed0``: the report's runs per case key)."""
    if runs.on:
        return mc.metrics_of(runs.jobs)
    return {k: [r.metrics for r in rs] for k, rs in seed0.items() if k in {c.key for c in cs.CASES}}


def write(out: Path, runs: MonteCarlo) -> tuple[list[Path], list[str]]:
    """table1_mc.csv/.md and the lines of report.md's Monte Carlo section (a line saying it is off when
    ``report.seeds`` < 2)."""
    if not runs.on:
        return [], ["## Monte Carlo Table 1", "", f"Off (report.seeds = {runs.seeds}; it needs at least 2 "
                    f"seeds, the default is {mc.DEFAULT_SEEDS}).", ""]
    metrics = mc.metrics_of(runs.jobs)
    heading = f"Monte Carlo Table 1 ({runs.seeds} seeds)"
    files, lines = mc_table.write(out, metrics, heading)
    where = ("`<case>/spread/seed_<k>/`" if any(runs.spread)
             else "`<case>/` (seed 0, Table 1's run) and `<case>/seed_<k>/`")
    half = ", ".join(f"{v:g}" for v in runs.spread)
    spread = (f"initial offset and heading spread: sim.eta0 + U(-1, 1) x ({half}) (m, m, deg), drawn by "
              f"numpy default_rng([seed, {mc.SPREAD_TAG:#x}]), the same for both laws"
              if any(runs.spread) else "no spread of the initial offset (report.spread.eta0 = 0)")
    text = [f"## {heading}", "",
            f"The paper's four cases over sim.seed = 0..{runs.seeds - 1} (sensor noise, bias process and "
            f"wave phases drawn from the seed; {spread}); runs in {where}, this call ran {len(runs.ran)} of "
            f"{len(runs.jobs)}. Figures 1 and 2 shade mean ± 1 std over these seeds.", "",
            Path(files[1]).read_text().split("\n", 2)[2], *_notes(lines), ""]
    return files, text
