"""The worked example (examples/compare_laws.py) runs as a researcher would run it, with short runs: its
tables hold both laws over the seeds and the proposed law settles first, as in Table 1."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pandas as pd
from PIL import Image

ROOT = Path(__file__).resolve().parents[1]


def test_compare_laws_runs_and_finds_the_proposed_law_faster(tmp_path: Path) -> None:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    done = subprocess.run([sys.executable, str(ROOT / "examples" / "compare_laws.py"), "--duration", "200",
                           "--seeds", "2", "--out", str(tmp_path)], capture_output=True, text=True, env=env,
                          timeout=600, check=False)
    assert done.returncode == 0, done.stderr[-2000:]
    runs = pd.read_csv(tmp_path / "metrics.csv")
    assert sorted(zip(runs["law"], runs["seed"], strict=True)) == [("baseline", 0), ("baseline", 1),
                                                                     ("proposed", 0), ("proposed", 1)]
    assert (runs["status"] == "ok").all()
    table = pd.read_csv(tmp_path / "comparison.csv", index_col=["metric", "law"])
    settle = table.loc["settling_time"]
    assert (settle["n"] == 2).all()
    assert settle.loc["proposed", "mean"] < settle.loc["baseline", "mean"]  # 166 s against 183 s
    assert settle.loc["proposed - baseline", "ci_high"] < 0  # seed by seed, significantly
    mean = runs[runs["law"] == "proposed"]["settling_time"].mean()
    assert settle.loc["proposed", "mean"] == mean
    with Image.open(tmp_path / "compare_laws.png") as im:
        assert round(im.info["dpi"][0]) == 300
    assert (tmp_path / "compare_laws.pdf").is_file() and "figure:" in done.stdout
