"""A user's own control law, outside the package: the README's example run as a new user would, the
prototyping (plain numpy) path against the compiled law, and bad law modules as one-line errors."""

from __future__ import annotations

import json
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

from dpexp.config.validation import ConfigError, validate
from dpexp.core import engine
from dpexp.core.reference import integrate_reference

ROOT = Path(__file__).resolve().parent.parent
SECTION = "## Your own control law"


def readme_blocks(title: str = SECTION) -> tuple[dict[str, str], str]:
    """The files (``# file: PATH`` blocks) and the ``# run`` commands of the README's section ``title``."""
    text = (ROOT / "README.md").read_text()
    start = text.index(title)
    end = text.find("\n## ", start + len(title))
    section = text[start:end if end > 0 else None]
    files, run = {}, None
    for body in re.findall(r"```[a-z]*\n(.*?)```", section, flags=re.S):
        first, _, rest = body.partition("\n")
        if first.startswith("# file: "):
            files[first[len("# file: "):].strip()] = body
        elif first.strip() == "# run":
            run = rest
    assert files and run, "the README's law section must hold # file: blocks and one # run block"
    return files, run


def write_files(folder: Path, files: dict[str, str]) -> None:
    for rel, body in files.items():
        path = folder / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(body)


@pytest.mark.slow
def test_readme_example_runs_from_a_fresh_folder(tmp_path):
    """Exactly the README's blocks, in a folder outside the repository: the PD law settles."""
    files, run = readme_blocks()
    assert not str(tmp_path).startswith(str(ROOT))
    write_files(tmp_path, files)
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}"}
    out = subprocess.run(["bash", "-euo", "pipefail", "-c", run], cwd=tmp_path, env=env, capture_output=True,
                         text=True, timeout=900)
    assert out.returncode == 0, out.stderr[-2000:]
    settling = float(out.stdout.strip().splitlines()[-1])
    assert math.isfinite(settling) and 0.0 < settling < 1000.0
    with h5py.File(tmp_path / "runs" / "pd" / "run.h5", "r") as f:
        err = f["controller/error"]
        assert list(err.attrs["component_units"]) == ["m", "m", "rad"] and err.shape == f["eta"].shape
        assert f.attrs["controller"] == "pd"
        np.testing.assert_allclose(err[-1], f["eta"][-1], atol=1.5)  # psi ~ 0: body ~ earth frame
    metrics = json.loads((tmp_path / "runs" / "pd" / "metrics.json").read_text())
    assert metrics["status"] == "ok"


def _pd_folder(tmp_path: Path, plain: bool) -> Path:
    """The README's law in a folder; ``plain``: with its @njit line removed (the prototyping path)."""
    files, _ = readme_blocks()
    if plain:
        files = {k: v.replace("@njit(cache=True)\n", "") for k, v in files.items()}
    folder = tmp_path / ("plain" if plain else "compiled")
    write_files(folder, files)
    return folder


def _config(folder: Path, monkeypatch, *extra: str):
    from dpexp.apps.api import compose

    monkeypatch.chdir(folder)
    return validate(compose(["controller=pd", "sensors=paper", "sim.duration=20", *extra]))


@pytest.mark.slow
def test_prototype_and_compiled_law_agree(tmp_path, monkeypatch, capfd):
    """The plain numpy law (object mode) and the compiled one give the same run; both agree with the
    numpy reference loop to 1e-9."""
    from dpexp.apps.runner import prepare

    runs = {}
    for plain in (False, True):
        cfg = _config(_pd_folder(tmp_path, plain), monkeypatch)
        cfg, prob = prepare(cfg)
        assert prob.law.component.prototype is plain
        runs[plain] = engine.integrate(prob)
        if not plain:
            ref = integrate_reference(cfg, prob.waves)
    assert "prototyping path" in capfd.readouterr().err
    fast, slow = runs[False], runs[True]
    for name, data in fast.signals.items():
        np.testing.assert_allclose(slow.signals[name], data, rtol=1e-12, atol=1e-9, err_msg=name)
        scale = max(np.abs(ref.signals[name]).max(), 1e-30)
        np.testing.assert_allclose(data, ref.signals[name], rtol=1e-9, atol=1e-9 * scale, err_msg=name)
    assert "controller/error" in fast.signals


BAD = {
    "missing file": (None, "controller.component: .*nowhere.py: cannot be read"),
    "a directory": ("DIR", "controller.component: sub is a directory; allowed: the path of a .py file"),
    "a text file": ("TXT", "controller.component: notes.txt is not a .py file; allowed: the path of a .py"),
    "syntax error": ("ROLE = 'law'\ndef law(:\n", r"controller.component: .*bad.py:2: SyntaxError"),
    "no ROLE": ("x = 1\n", "ROLE is None; allowed: ROLE = 'law'"),
    "raises on import": ("raise RuntimeError('boom')\n", "bad.py:1: RuntimeError: boom"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_law_modules_are_one_line_errors(tmp_path, monkeypatch, case):
    source, pattern = BAD[case]
    spec = "nowhere.py"
    if source == "DIR":
        (tmp_path / "sub").mkdir()
        spec = "sub"
    elif source == "TXT":
        (tmp_path / "notes.txt").write_text("not a module\n")
        spec = "notes.txt"
    elif source is not None:
        (tmp_path / "bad.py").write_text(source)
        spec = "bad.py"
    from dpexp.apps.api import compose

    monkeypatch.chdir(tmp_path)
    with pytest.raises(ConfigError) as err:
        validate(compose([f"controller.component={spec}"]))
    assert "\n" not in str(err.value) and re.search(pattern, str(err.value)), str(err.value)


def test_an_empty_law_component_is_named(tmp_path, monkeypatch):
    from dpexp.apps.api import compose

    monkeypatch.chdir(tmp_path)
    with pytest.raises(ConfigError, match=r"^controller.component: empty; allowed: a module such as"):
        validate(compose(["controller.component="]))


def test_wrong_signature_and_pack_sizes(tmp_path, monkeypatch):
    """A law of the wrong arity, and a pack whose vectors do not match the layouts, are refused at
    validation with one line naming controller.component."""
    files, _ = readme_blocks()
    write_files(tmp_path, files)
    law = tmp_path / "pd_law.py"
    good = law.read_text()
    law.write_text(good.replace("def law(p, x, dx, w,", "def law(p, x, w,"))
    with pytest.raises(ConfigError, match=r"controller.component: .*law takes 9 arguments"):
        _config(tmp_path, monkeypatch)
    law.write_text(good.replace("return PARAMS.pack(", "return STATE.zeros(), PARAMS.pack("))
    with pytest.raises(ConfigError, match=r"controller.component: .*pack gave PARAMS of shape \(0,\)"):
        _config(tmp_path, monkeypatch)


def test_an_edited_law_file_is_not_a_reuse(tmp_path, monkeypatch, capsys):
    """A finished run records the sha256 of every component loaded from a file (its ``inputs``): after an
    edit of the law module the same config is run again, not reused."""
    from dpexp.apps.reuse import inputs_unchanged
    from dpexp.physics.mss_file import file_sha256

    files, _ = readme_blocks()
    write_files(tmp_path, files)
    monkeypatch.chdir(tmp_path)
    law = tmp_path / "pd_law.py"
    resolved = "controller:\n  name: pd\n  component: pd_law.py\nloads: {}\nship:\n  hydro_file: null\n"
    stored = {str(law.resolve()): file_sha256(law)}
    assert inputs_unchanged(stored, resolved)
    law.write_text(law.read_text().replace("- p[KD + i] * nu[i]", "- 0.5 * p[KD + i] * nu[i]"))
    assert not inputs_unchanged(stored, resolved)
    assert "pd_law.py: its content changed since the earlier run" in capsys.readouterr().err
    assert not inputs_unchanged({}, resolved)  # a run that did not record the law's source
