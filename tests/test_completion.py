"""Shell completion: the function `dpexp -sc install=bash` installs, called as bash calls it on TAB."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from dpexp.apps.completion import query

BIN = Path(sys.executable).parent  # the environment's dpexp script


def _tab(line: str, install: str = "install=bash") -> list[str]:
    """COMPREPLY of Hydra's bash function for ``line`` with the cursor at its end, as bash fills it."""
    script = (f'eval "$(dpexp -sc {install})"\n'
              f'COMP_LINE="{line}"; COMP_POINT=${{#COMP_LINE}}; COMP_WORDS=($COMP_LINE)\n'
              'COMP_CWORD=$(( ${#COMP_WORDS[@]} - 1 ))\n'
              '[[ "$COMP_LINE" == *" " ]] && COMP_CWORD=${#COMP_WORDS[@]}\n'
              'hydra_bash_completion; printf "%s\\n" "${COMPREPLY[@]}"\n')
    env = {**os.environ, "PATH": f"{BIN}{os.pathsep}{os.environ.get('PATH', '')}"}
    out = subprocess.run(["bash", "-c", script], capture_output=True, text=True, env=env, timeout=120)
    assert out.returncode == 0 and "error" not in out.stderr.lower(), out.stderr
    return [w for w in out.stdout.split("\n") if w]


@pytest.mark.skipif(shutil.which("bash") is None or not (BIN / "dpexp").exists(), reason="needs bash, dpexp")
def test_bash_completes_keys_options_and_commands_through_the_installed_function():
    assert "ship=" in _tab("dpexp run sh")
    assert set(_tab("dpexp run ship=")) == {"ship=semisub", "ship=supply", "ship=supply76"}
    assert _tab("dpexp ru") == ["run"]
    assert "sea=state3" in _tab("dpexp capability sea=")


def test_zsh_install_loads_bash_emulation_first_and_bad_requests_are_one_line(tmp_path):
    run = [sys.executable, "-m", "dpexp.cli", "-sc"]
    zsh = subprocess.run([*run, "install=zsh"], capture_output=True, text=True, timeout=120)
    assert zsh.returncode == 0
    assert zsh.stdout.splitlines()[0] == "autoload -Uz bashcompinit && bashcompinit"
    assert "hydra_bash_completion" in zsh.stdout and zsh.stdout.rstrip().endswith("dpexp")
    bad = subprocess.run([*run, "install=fish"], capture_output=True, text=True, timeout=60, cwd=tmp_path)
    assert bad.returncode == 2 and len(bad.stderr.splitlines()) == 1 and "allowed: install=bash" in bad.stderr


@pytest.mark.parametrize(("line", "expected"), [
    ("dpexp ", ["run", "ship", "sweep", "report", "capability", "tune", "version"]),
    ("dpexp s", ["ship", "sweep"]),
    ("dpexp ship ", ["import-mss", "convert"]),
    ("dpexp sweep c", ["collect"]),
    ("dpexp sweep collect ", []),
    ("dpexp version ", []),
])
def test_the_command_words_are_completed_here(line, expected):
    assert query(line) == expected


def test_overrides_after_the_command_are_hydras_completions():
    keys = query("dpexp run controller.K1")
    assert "controller.K1_scale=" in keys and all(k.startswith("controller.K1") for k in keys)
    assert query("dpexp run sensors=") == [f"sensors={n}" for n in sorted(
        p.stem for p in (Path(__file__).resolve().parents[1] / "dpexp" / "conf" / "sensors").glob("*.yaml"))]
