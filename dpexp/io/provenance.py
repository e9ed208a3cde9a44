"""Provenance of a run file: the dpexp version, the git commit when dpexp runs from a checkout, and the
versions of Python and of the packages that shape the results (root attributes of run.h5).
"""

from __future__ import annotations

import platform
import subprocess
from functools import lru_cache
from importlib import metadata
from pathlib import Path

from dpexp._version import __version__

PACKAGES = ("numpy", "scipy", "numba", "h5py", "hydra-core")


def _version(package: str) -> str:
    try:
        return metadata.version(package)
    except metadata.PackageNotFoundError:
        return ""


def _git(root: Path, *args: str) -> str:
    try:
        out = subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True, timeout=5,
                             check=True)
    except (OSError, subprocess.SubprocessError):
        return ""
    return out.stdout.strip()


@lru_cache(maxsize=1)
def git_state() -> tuple[str, str]:
    """(commit, dirty) of the checkout dpexp is imported from: the full hash and "true" when tracked
    files differ from it; ("", "") when dpexp is not run from a git checkout (an installed wheel)."""
    root = Path(__file__).resolve().parents[2]
    if not (root / ".git").exists():
        return "", ""
    commit = _git(root, "rev-parse", "HEAD")
    if not commit:
        return "", ""
    dirty = _git(root, "status", "--porcelain", "--untracked-files=no")
    return commit, "true" if dirty else "false"


@lru_cache(maxsize=1)
def provenance() -> dict[str, str]:
    """The provenance attributes of a run file: ``dpexp_version``, ``git_commit`` and ``git_dirty``
    (empty outside a checkout), ``python_version`` and ``<package>_version`` for numpy, scipy, numba,
    h5py and hydra-core (``hydra_core_version``)."""
    commit, dirty = git_state()
    out = {"dpexp_version": __version__, "git_commit": commit, "git_dirty": dirty,
           "python_version": platform.python_version()}
    out.update({f"{p.replace('-', '_')}_version": _version(p) for p in PACKAGES})
    return out
