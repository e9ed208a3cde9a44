"""A user's configs in the user's folder: ./conf and $DPEXP_CONF_PATH on the search path, `ship import-mss`
into ./conf/ship, where dpexp looked for a missing option, and "did you mean" hints."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

from dpexp.config.suggest import closest, with_hint
from dpexp.io.store import load_run

CONF = Path(__file__).resolve().parents[1] / "dpexp" / "conf"


def _dpexp(args: list[str], cwd: Path, env: dict | None = None, exe: list[str] | None = None):
    full = {k: v for k, v in os.environ.items() if k != "DPEXP_CONF_PATH"} | (env or {})
    return subprocess.run([*(exe or [sys.executable, "-m", "dpexp.cli"]), *args], cwd=cwd, env=full,
                          capture_output=True, text=True, timeout=600)


def test_import_mss_writes_into_the_working_folders_conf_and_runs_without_searchpath(mss_dir, tmp_path):
    out = _dpexp(["ship", "import-mss", str(mss_dir / "supply.mat"), "--name", "mine"], tmp_path)
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "conf" / "ship" / "mine.yaml").is_file()
    command = out.stdout.split("use it with: ")[1].strip()
    assert command == "dpexp run ship=mine"  # nothing else needed from this folder
    run = _dpexp(["run", "ship=mine", "sim.duration=10", "hydra.run.dir=r"], tmp_path)
    assert run.returncode == 0, run.stderr
    assert load_run(tmp_path / "r").attrs["wave_model"].startswith("mss:supply.mat")


def test_a_folder_on_dpexp_conf_path_is_searched_and_a_missing_option_says_where(tmp_path):
    mine = tmp_path / "elsewhere"
    (mine / "sea").mkdir(parents=True)
    shutil.copy(CONF / "sea" / "calm.yaml", mine / "sea" / "flat.yaml")
    work = tmp_path / "work"
    work.mkdir()
    refused = _dpexp(["run", "sea=flat", "sim.duration=5", "hydra.run.dir=r"], work)
    assert refused.returncode == 2 and len(refused.stderr.strip().splitlines()) == 1
    assert f"not a known option of {CONF}/sea;" in refused.stderr and not (work / "r").exists()
    env = {"DPEXP_CONF_PATH": f"{tmp_path / 'missing'}{os.pathsep}{mine}"}
    ran = _dpexp(["run", "sea=flat", "sim.duration=5", "hydra.run.dir=r"], work, env)
    assert ran.returncode == 0, ran.stderr
    typo = _dpexp(["run", "sea=flt"], work, env)
    assert typo.returncode == 2
    assert f"of {CONF}/sea or {mine}/sea (did you mean 'flat'?); allowed:" in typo.stderr


@pytest.mark.parametrize(("line", "hint"), [
    ("ship: 'suply' is not a known option; allowed: semisub, supply, supply76", "'supply'"),
    ("sim.durtion: unknown key; allowed: duration, dt, log_dt", "'sim.duration'"),
    ("controler: unknown key; allowed: ship, sea, controller", "'controller'"),
    ("command: 'reprot' is not known; allowed: run, ship, report", "'report'"),
    ("controller.position: 'Filtered' is not allowed; allowed: filtered, observer", "'filtered'"),
    ("a.b: 'obsrver' is not allowed; allowed: filtered (the chain), observer (eq. 12)", "'observer'"),
])
def test_with_hint_names_the_closest_allowed_name(line, hint):
    hinted = with_hint(line)
    head, _, allowed = hinted.partition("; allowed: ")
    assert head.endswith(f"(did you mean {hint}?)") and line.endswith(allowed)


@pytest.mark.parametrize("line", [
    "ship: 'xyz' is not a known option; allowed: semisub, supply",     # nothing close
    "ship: 'supply' is odd; allowed: semisub, supply",                 # the value is allowed
    "sim.dt: 0.5 is out of range; allowed: 0.001 to 0.2",              # a number, not a name
    "sim.seed: '0,1' is a sweep, which needs -m; allowed without -m: one value",
])
def test_with_hint_leaves_lines_without_a_close_name_alone(line):
    assert with_hint(line) == line


def test_closest_is_case_insensitive_and_returns_the_allowed_spelling():
    assert closest("PROPOSED", ["baseline", "proposed"]) == "proposed"
    assert closest("K1_scal", ["K1", "K1_scale", "K2_scale"]) == "K1_scale"
    assert closest("zzz", ["baseline", "proposed"]) is None


def test_the_command_line_suggests_for_options_keys_and_commands(tmp_path):
    for args, hint in [(["run", "controller=proposd"], "'proposed'"), (["run", "sim.durtion=3"],
                       "'sim.duration'"), (["rn"], "'run'"), (["report", "sea=stat3"], "'state3'")]:
        out = _dpexp(args, tmp_path)
        assert out.returncode == 2 and f"(did you mean {hint}?)" in out.stderr, (args, out.stderr)
        assert len(out.stderr.strip().splitlines()) == 1 and not list(tmp_path.iterdir())


@pytest.mark.slow
def test_a_wheel_install_imports_an_mss_ship_and_runs_it_without_searchpath(mss_dir, tmp_path):
    """A wheel of dpexp in a fresh venv (its dependencies taken from this environment's site-packages, on
    the path after the venv's own): `ship import-mss` then `run ship=NAME` from the user's folder."""
    root = Path(__file__).resolve().parents[1]
    wheel = subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", str(root), "-w",
                            str(tmp_path / "dist")], capture_output=True, text=True, timeout=600)
    if wheel.returncode != 0:
        pytest.skip(f"cannot build a wheel here: {wheel.stderr.strip()[-200:]}")
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True, timeout=120)
    site = next((venv / "lib").glob("python*/site-packages"))
    (site / "deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    py = str(venv / "bin" / "python")
    pip = [sys.executable, "-m", "pip", "--python", py, "install", "-q", "--no-deps"]
    subprocess.run([*pip, *map(str, (tmp_path / "dist").glob("dpexp-*.whl"))], check=True, timeout=300)
    user = tmp_path / "user"
    user.mkdir()
    exe = [py, "-m", "dpexp.cli"]
    env = {"PYTHONPATH": "", "DPEXP_CONF_PATH": ""}
    where = subprocess.run([py, "-c", "import dpexp; print(dpexp.__file__)"], capture_output=True,
                           text=True, cwd=user, env={**os.environ, **env}, check=True).stdout
    assert where.startswith(str(site)), where  # the wheel's dpexp, not the checkout's
    out = _dpexp(["ship", "import-mss", str(mss_dir / "supply.mat"), "--name", "mine"], user, env, exe)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split("use it with: ")[1].strip() == "dpexp run ship=mine"
    run = _dpexp(["run", "ship=mine", "sim.duration=10", "hydra.run.dir=r"], user, env, exe)
    assert run.returncode == 0, run.stderr
    assert load_run(user / "r").attrs["wave_model"].startswith("mss:supply.mat")
