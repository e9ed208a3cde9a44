"""Start-up honesty: one line on stderr when numba compiles, none when the kernels come from the cache."""

from __future__ import annotations

import io
import os
import subprocess
import sys

import numba
from numba.core import event

from dpexp.numerics.compile_notice import MESSAGE, CompileNotice

KERNEL = """
import numba
from dpexp.numerics import compile_notice
compile_notice.install()

@numba.njit(cache=True)
def twice(x):
    return 2.0 * x

@numba.njit(cache=True)
def thrice(x):
    return 3.0 * x

print(twice(1.5) + thrice(1.0))
"""


def test_the_notice_is_said_once_per_process_however_many_functions_compile():
    stream = io.StringIO()
    notice = CompileNotice(stream)
    event.register("numba:compile", notice)
    try:
        numba.njit(lambda x: x + 1.0)(1.0)
        numba.njit(lambda x: x - 1.0)(1.0)
    finally:
        event.unregister("numba:compile", notice)
    assert stream.getvalue() == MESSAGE + "\n"


def test_a_compiling_process_says_it_and_one_loading_from_the_cache_is_silent(tmp_path):
    (tmp_path / "kernel.py").write_text(KERNEL)
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache"), "PYTHONPATH": os.pathsep.join(
        [str(tmp_path), *filter(None, [os.environ.get("PYTHONPATH")])])}
    runs = [subprocess.run([sys.executable, "-c", "import kernel"], capture_output=True, text=True, env=env,
                           cwd=tmp_path, timeout=300) for _ in range(2)]
    assert [r.stdout.strip() for r in runs] == ["6.0", "6.0"]
    assert runs[0].stderr.splitlines() == [MESSAGE]  # compiled: one line for both functions
    assert runs[1].stderr == ""  # loaded from the cache: nothing
