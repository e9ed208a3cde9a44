"""The report's loops compiled side by side: one warm-up run per distinct loop, none for a cached one."""

from __future__ import annotations

from omegaconf import OmegaConf

from dpexp.apps import precompile
from dpexp.apps.api import compose, simulate
from dpexp.apps.runner import prepare
from dpexp.config.validation import validate


def _plain(overrides: list[str]) -> dict:
    return OmegaConf.to_container(compose(overrides), resolve=True)


def test_one_short_run_per_distinct_loop_and_numbers_never_make_another(monkeypatch):
    monkeypatch.setattr(precompile, "cached", lambda loop, batched=False: False)
    configs = [_plain(o) for o in ([], ["controller.K1_scale=2"], ["sim.seed=3", "sim.duration=50"],
                                   ["controller=baseline"], ["controller=baseline", "ship=semisub"],
                                   ["controller=pid", "observer=passive"])]
    loops = precompile.distinct_loops(configs)
    names = {prepare(validate(c))[1].loop.__name__ for c in loops}
    every = {prepare(validate(c))[1].loop.__name__ for c in configs}
    assert len(loops) == len(names) == len(every) == 2  # the NN laws' loop; the PID on the observer's
    assert all(c["sim"]["duration"] == precompile.WARM_STEPS * c["sim"]["dt"] for c in loops)
    assert all(c["sim"]["batch"] == 2 for c in loops)  # batched as the real runs: run_points too
    long_runs = precompile.distinct_loops([_plain(["sim.duration=40000"])])
    assert long_runs[0]["sim"]["batch"] == "off"  # their logs pass 32 MiB: each runs alone
    assert precompile.warm(configs[:3], workers=4) == 0  # one loop: the batch compiles it itself


def test_a_loop_compiled_in_this_process_is_not_warmed_again():
    cfg = _plain(["controller=baseline", "sim.duration=1"])
    simulate(compose(["controller=baseline", "sim.duration=1"]))
    assert precompile.cached(prepare(validate(cfg))[1].loop)
    from dpexp.core.batch import integrate_batch

    integrate_batch([prepare(validate(cfg))[1]] * 2)
    assert precompile.cached(prepare(validate(cfg))[1].loop, batched=True)
    assert precompile.distinct_loops([cfg]) == []
