"""Shared fixtures: where the MSS test data live, and small configs."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

# The MSS vessel files: ../shared/mss beside the checkout, or wherever DPEXP_MSS_DIR points.
MSS_DIR = Path(os.environ.get("DPEXP_MSS_DIR", Path(__file__).resolve().parents[2] / "shared" / "mss"))


@pytest.fixture(scope="session")
def mss_dir() -> Path:
    if not (MSS_DIR / "supply.mat").is_file():
        pytest.skip(f"MSS vessel files not found in {MSS_DIR}")
    return MSS_DIR


@pytest.fixture
def tiny(tmp_path):
    """A 4 MiB tmpfs, unmounted afterwards; skipped where it cannot be mounted."""
    mnt = tmp_path / "mnt"
    mnt.mkdir()
    if os.geteuid() != 0 or shutil.which("mount") is None:
        pytest.skip("mounting a tmpfs needs root")
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=4m", "tmpfs", str(mnt)],
                      capture_output=True).returncode != 0:
        pytest.skip("this machine does not allow mounting a tmpfs")
    yield mnt
    subprocess.run(["umount", "-l", str(mnt)], capture_output=True)
