"""Fuzz of the whole config schema: every field, hostile values; either one clean line or a working run.

The property (hypothesis, deterministic): start from a composed config (the default, either other law, or
a grid), put hostile values into 1-3 drawn places (any leaf, list entry, list or group: NaN, +-inf,
+-1e308, negative, zero, huge integers, strings, lists, mappings, None, bools, wrong-length lists, deleted
or unknown keys, and the documented range's own bounds and just beyond). The outcome must be a
ConfigError (or the pre-check's PrecheckError for a grid point) of one line starting with a mutated
field's dotted path or its group, or a config that builds its numeric problem, integrates a few steps
and writes its run file. Nothing else may be raised. A smaller set goes through the real CLI.
"""

from __future__ import annotations

import copy
import math
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from omegaconf import OmegaConf

from dpexp import compose
from dpexp.apps.precheck import PrecheckError, _grid_size
from dpexp.config.ranges import RANGES, range_of, range_text
from dpexp.config.validation import ConfigError, validate

# on one pytest-xdist worker: its module fixtures are computed once
pytestmark = pytest.mark.xdist_group("fuzz")

BASES = {name: OmegaConf.to_container(compose(ov), resolve=True) for name, ov in {
    "proposed": [], "baseline": ["controller=baseline"], "open_loop": ["controller=open_loop"],
    "pid": ["controller=pid", "observer=passive"], "semisub": ["ship=semisub"],
    "pid_direct": ["controller=pid", "controller.position=filtered", "controller.velocity=true",
                   "controller.tuning=direct", "controller.Kp=[1e5,1e5,1e8]", "controller.Kd=[1e6,1e6,1e9]",
                   "controller.Ki=[1e3,1e3,1e6]", "controller.tau_max=[1e6,1e6,1e8]",
                   "controller.T_aw=[50,50,50]"],
    "grid": ["grid=k1_k2", "sea=calm"], "capability": ["capability=default"], "tune": ["tune=default"]
}.items()}
# The base config whose law has a RANGES key (the proposed law's unless named here).
RANGE_BASE = {"controller.tau": "open_loop",
              **{f"ship.thrusters.{k}": "semisub" for k in ("angle0", "angle_min", "angle_max", "rate")},
              **{f"controller.{k}": "pid" for k in ("omega_n", "zeta", "ki_ratio")},
              **{f"controller.{k}": "pid_direct" for k in ("Kp", "Kd", "Ki", "tau_max", "T_aw")},
              **{k: "capability" for k in RANGES if k.startswith("capability.")},
              **{k: "tune" for k in RANGES if k.startswith("tune.")}}
HOSTILE = [math.nan, math.inf, -math.inf, 1e308, -1e308, -1, -1.5, 0, 0.0, 1, 2**63, 2**64, 2**70, -2**70,
           10**400, 10**5000, "abc", "", "1e3", "???", [], [0.0], [1, 2, 3, 4], [[1, 2], [3]], {}, {"x": 1},
           None, True, False]
SIZES = {"sea.waves.n_freq": (1, 100), "sea.waves.n_dir": (1, 36), "sea.waves.heading_step": (0.5, 90.0),
         "controller.nodes": (1, 100)}  # memory-driving fields: moderate values instead of the far bound


def dotted(path: tuple) -> str:
    """``("sim", "eta0", 2)`` -> ``sim.eta0[2]``."""
    out = ""
    for p in path:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else str(p))
    return out


def leaves(node, path: tuple = ()) -> list[tuple]:
    """Every place of a plain config: groups, leaves, lists and their entries."""
    out = [path] if path else []
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
    for key, value in items:
        out += leaves(value, (*path, key))
    return out


BASES["grid"]["grid"]["params"] = {k: v[:3] for k, v in BASES["grid"]["grid"]["params"].items()}  # 9 points
PLACES = {name: [*leaves(cfg), ("grid",), ("bogus",)] for name, cfg in BASES.items()}


def candidates(path: tuple) -> list:
    """The hostile values, plus the documented range's bounds and just beyond them for this place."""
    key = dotted(path)
    rng = range_of(key)
    if rng is None:
        return HOSTILE
    lo, hi = SIZES.get(key, (rng.low, rng.high))
    near = [lo, hi, (lo + hi) / 2, lo - abs(lo) * 1e-6 - 1e-9, rng.high * (1 + 1e-6) + 1e-9]
    if isinstance(rng.low, int) and isinstance(rng.high, int):
        near = [int(v) for v in near if math.isfinite(v)]
    return HOSTILE + near


@st.composite
def mutated(draw):
    """(config, mutated places) with 1-3 mutations of one base config."""
    name = draw(st.sampled_from(sorted(BASES)))
    cfg = copy.deepcopy(BASES[name])
    done = []
    for _ in range(draw(st.integers(1, 3))):
        path = draw(st.sampled_from(PLACES[name]))
        *parents, leaf = path
        node = cfg
        for p in parents:
            ok = (isinstance(node, dict) and p in node) or (isinstance(node, list) and isinstance(p, int)
                                                           and 0 <= p < len(node))
            node = node[p] if ok else None
        in_list = isinstance(node, list) and isinstance(leaf, int) and 0 <= leaf < len(node)
        if not (in_list or (isinstance(node, dict) and isinstance(leaf, str))):
            continue
        op = draw(st.sampled_from(["set"] * 8 + ["delete", "unknown"]))
        if op == "delete":
            node.pop(leaf) if isinstance(node, list) else node.pop(leaf, None)
        elif op == "unknown" and isinstance(node, dict):
            node["bogus_key"] = 1
            path = (*parents, "bogus_key")
        else:
            node[leaf] = draw(st.sampled_from(candidates(path)))
        done.append(path)
    return cfg, done


def _clean_refusal(err: Exception, places: list[tuple]) -> None:
    msg = str(err)
    assert "\n" not in msg and msg, repr(msg)
    prefixes = {dotted(p[:k]) for p in places for k in range(1, len(p) + 1)} or {""}
    assert msg.startswith(tuple(prefixes)), (msg, places)


def _runs(typed, run_dir: Path) -> str:
    """The numeric problem, a few integration steps, metrics and the run file: no exception."""
    from dpexp.apps import runner
    from dpexp.core import engine

    eff, prob = runner.prepare(typed)
    prob = replace(prob, n_steps=min(prob.n_steps, 20))
    result = runner.finish(eff, prob, engine.integrate(prob))
    runner.write_result(run_dir, result, eff.store.compression)
    assert (run_dir / "run.h5").is_file()
    return result.status


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("fuzz")


@settings(max_examples=300, derandomize=True, deadline=None, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(mutated())
def test_hostile_configs_are_refused_in_one_line_or_run(run_dir, case):
    cfg, places = case
    try:
        typed = validate(cfg)
        if typed.grid is not None:
            _grid_size(cfg)  # every point validated, as the pre-check does
            from dpexp.apps.sweep import grid_points

            typed = validate(grid_points(OmegaConf.create(cfg))[0][1])
    except (ConfigError, PrecheckError) as err:
        _clean_refusal(err, places)
        event("refused")
        return
    status = _runs(typed, run_dir)
    event(f"ran: {status}")
    assert status in ("ok", "diverged")


def _with(base: dict, path: tuple, value) -> dict:
    """``base`` with ``value`` at ``path``: only the nodes on the path copied (validate reads only)."""
    cfg = dict(base)
    node = cfg
    for p in path[:-1]:
        node[p] = dict(node[p]) if isinstance(node[p], dict) else list(node[p])
        node = node[p]
    node[path[-1]] = value
    return cfg


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(set(BASES) - {"tune"}))  # a tune space: dpexp.apps.tune_space
def test_every_place_with_every_hostile_value(name, run_dir):
    """One mutation at a time, exhaustively: every place of the config, every hostile value."""
    own = {"proposed": None, "baseline": ("controller",), "open_loop": ("controller",),
           "pid": ("controller", "observer"), "pid_direct": ("controller",), "semisub": ("ship",),
           "grid": ("grid",), "capability": ("capability",), "tune": ("tune",)}[name]
    counts, seen = {"refused": 0, "ran": 0}, set()
    for path in [p for p in PLACES[name] if own is None or p[0] in own]:
        for value in candidates(path):
            cfg = _with(BASES[name], path, value)
            try:
                typed = validate(cfg)
                if typed.grid is not None:
                    _grid_size(cfg)
                    continue
            except (ConfigError, PrecheckError) as err:
                _clean_refusal(err, [path])
                counts["refused"] += 1
                continue
            if repr(typed) not in seen:  # one run per distinct accepted config
                seen.add(repr(typed))
                assert _runs(typed, run_dir) in ("ok", "diverged"), (path, value)
            counts["ran"] += 1
    assert counts["refused"] > 0 and counts["ran"] > 0, counts


def _put(cfg: dict, key: str, value) -> str:
    """Put ``value`` at a RANGES key (entry 0 of a vector, entries [0][1] and [1][0] of a matrix);
    returns the dotted place the value went to."""
    name, _, index = key.partition("[")
    *parents, leaf = name.split(".")
    node, place = cfg, []
    for p in parents:
        node = node[p]
        place.append(p)
        if isinstance(node, list):  # a list of records (ship.thrusters): its first one
            node = node[0]
            place[-1] += "[0]"
    if place != parents:
        name = ".".join([*place, leaf])
    old = node.get(leaf)  # a record's optional field may be absent (an azimuth's angle range)
    if name in ("ship.M", "ship.D"):
        node[leaf] = [[value if i + j == 1 else old[i][j] for j in range(3)] for i in range(3)]
        return f"{name}[0][1]"
    if isinstance(old, list):
        i = int(index.rstrip("]")) if index else 0
        old[i] = value
        return f"{name}[{i}]"
    node[leaf] = value
    return name if place != parents else key


def _bounds(rng) -> tuple[list, list]:
    """(values just outside the range, the range's own extreme values)."""
    if isinstance(rng.low, int) and isinstance(rng.high, int):
        return [rng.low - 1, rng.high + 1], [rng.low, rng.high]
    lo = rng.low + max(abs(rng.high) * 1e-9, 1e-12) if rng.open_low else rng.low
    out = [rng.low if rng.open_low else rng.low - max(abs(rng.low) * 1e-6, 1e-9),
           rng.high + max(abs(rng.high) * 1e-6, 1e-9)]
    return out, [lo, rng.high]


@pytest.mark.slow
@pytest.mark.parametrize("key", sorted(RANGES))
def test_every_range_is_enforced_and_its_extremes_run(key, run_dir):
    """Just beyond either bound is refused with the documented range; the extreme values themselves give
    a run (or a refusal by a relation between fields, never by the range)."""
    rng = RANGES[key]
    base = BASES[RANGE_BASE.get(key, "proposed")]
    outside, inside = _bounds(rng)
    for value in outside + inside:
        cfg = copy.deepcopy(base)
        place = _put(cfg, key, value)
        try:
            typed = validate(cfg)
        except ConfigError as err:
            refused_by_range = str(err).startswith(f"{place}: ") and range_text(place, rng) in str(err)
            assert refused_by_range == (value in outside), (value, str(err))
            continue
        assert value in inside, (key, value)
        assert _runs(typed, run_dir) in ("ok", "diverged")


CLI = [
    (["sea.waves.hs=1e308"], "sea.waves.hs"), (["sea.current.direction=nan"], "sea.current.direction"),
    (["controller.theta0=inf"], "controller.theta0"), (["sim.duration=1e308"], "sim.duration"),
    (["sim.seed=18446744073709551616"], "sim.seed"),
    (["sea.waves.spreading_s=1000"], "sea.waves.spreading_s"),
    (["ship.wind.AF=-1"], "ship.wind.AF"), (["controller.nodes=1000000000"], "controller.nodes"),
    (["sim.eta0=[1e5,0,0]"], "sim.eta0[0]"), (["paths.runs="], "paths.runs"),
    (["sim.seed=0,1"], "sim.seed"), (["sim.log_dt=${sim.nope}"], "sim.log_dt"),
    (["-m", "sim.seed=range(1,1)"], "sim.seed"), (["-m", "+sweep=k2_scale", "controller.K2_scale=-1,2"],
                                                  "controller.K2_scale"),
    (["grid=k2_scale", "grid.params={controller.K2_scale:[]}"], "grid.params.controller.K2_scale"),
    (["controller=open_loop", "controller.tau=[1e300,0,0]"], "controller.tau[0]"),
]


@pytest.mark.slow
@pytest.mark.parametrize("overrides,field", CLI, ids=[c[1] for c in CLI])
def test_hostile_input_through_the_cli_is_one_line_exit_2_and_writes_nothing(overrides, field, tmp_path):
    exe = Path(sys.executable).parent / "dpexp"
    out = subprocess.run([str(exe), "run", f"paths.runs={tmp_path / 'runs'}", "sim.duration=1",
                          f"hydra.sweep.dir={tmp_path / 'sweep'}", *overrides],
                         capture_output=True, text=True, cwd=tmp_path, timeout=300)
    err = out.stderr.strip()
    assert out.returncode == 2, out.stderr
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert err.startswith(f"dpexp: error: {field}:"), err
    assert not list(tmp_path.rglob("*")), "nothing may be written"
