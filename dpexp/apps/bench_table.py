"""The benchmark's table (:mod:`dpexp.apps.bench`): one line per figure, its median and what it means."""

from __future__ import annotations

from pathlib import Path


def _row(name: str, value: str, meaning: str) -> str:
    return f"{name:<34} {value:>16}   {meaning}"


def table(r: dict) -> str:
    """The table of a benchmark result ``r`` (bench.json's content)."""
    s, ref, g, h, c, m = r["single"], r["reference"], r["grid"], r["hydra"], r["compile"], r["memory"]
    lines = [f"dpexp benchmark: {r['machine']}", _row("figure", "median", "what"), "-" * 100]
    for d, v in s.items():
        lines.append(_row(f"single run {d} s", f"{v['wall_s'] * 1e3:.1f} ms",
                          f"{v['sim_s_per_wall_s']:,.0f} simulated s per wall s (one core)"))
    for name, v in r["loops"].items():
        lines.append(_row(f"1000 s: {name}", f"{v['wall_s'] * 1e3:.1f} ms",
                          f"{v['ratio']:.2f}x the paper's loop (observer and law included)"))
    lines.append(_row("numpy reference, 1000 s", f"{ref['scaled_1000_s']:.1f} s",
                      f"100 s run x 10 ({ref['sim_s_per_wall_s']:.0f} sim s/s); compiled is "
                      f"{ref['ratio']:,.0f}x faster"))
    lines.extend(_grid_rows(g))
    lines.append(_row("hydra multirun, per job", f"{h['per_job_s']:.3f} s",
                      f"(8 jobs - 1 job)/7; Hydra's own (no-op app, same config) "
                      f"{h['hydra_own_per_job_s']:.3f} s"))
    lines.append(_row("  dpexp adds per job", f"{h['dpexp_adds_per_job_s']:.3f} s",
                      f"the run and its files; the same run in-process {h['in_process_run_s']:.3f} s"))
    lines.append(_row("first run, empty numba cache", f"{c['first_run_empty_cache_s']:.1f} s",
                      "compile of the kernels, fresh process"))
    lines.append(_row("first run, cached", f"{c['first_run_cached_s']:.2f} s",
                      "fresh process, kernels loaded from the cache"))
    rss = f"{m['maxrss_1000_s_MiB']:.0f}/{m['maxrss_20000_s_MiB']:.0f} MiB"
    lines.append(_row("peak RSS 1000 s / 20,000 s", rss,
                      "whole process (Python, numpy, numba, Hydra included)"))
    return "\n".join(lines)


def _grid_rows(g: dict) -> list[str]:
    """Per grid row: lockstep batches beside one point at a time (runs/s, peak memory), the speed-up."""
    out = []
    for key, v in g.items():
        n, kind = key.split("_", 1)
        what = {"files": "run.h5 files", "no_files": "no files"}.get(kind, "one batch")
        lock = v["lockstep"]
        if "single" not in v:
            out.append(_row(f"grid {n} x 1000 s, {what}", f"{lock['runs_per_s']:.1f} runs/s",
                            f"lockstep, sim.batch={n}, no files: peak {lock['peak_MiB']:.0f} MiB"))
            continue
        one = v["single"]
        out.append(_row(f"grid {n} x 1000 s, {what}", f"{lock['runs_per_s']:.1f} runs/s",
                        f"lockstep (peak {lock['peak_MiB']:.0f} MiB) | single {one['runs_per_s']:.1f} runs/s "
                        f"(peak {one['peak_MiB']:.0f} MiB) | x{v['speedup']:.2f}"))
    return out


def cpu_model() -> str:
    """The CPU's model name (/proc/cpuinfo), or "unknown CPU"."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return "unknown CPU"
