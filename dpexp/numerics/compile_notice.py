"""One line on stderr when numba compiles dpexp's kernels, and only then.

A process that finds the kernels in numba's on-disk cache loads them in a fraction of a second; one that
does not (the first run after an install, an edit of a kernel's source, a new component or a new
combination of components) compiles them, which takes tens of seconds and printed nothing. numba
announces each real compilation with a ``numba:compile`` event (``numba.core.event``; a function loaded
from the cache raises none), so :func:`install` registers a listener that says so once per process.
"""

from __future__ import annotations

import sys
import threading

from numba.core import event

MESSAGE = ("dpexp: compiling the simulation kernels for these components (once after an install, an edit "
           "or a new component: about 20-90 s on 2 cores; later runs load them from the cache)")


class CompileNotice(event.Listener):
    """Prints :data:`MESSAGE` on the first compilation it hears of; the later ones pass silently."""

    def __init__(self, stream=None) -> None:
        self.stream = stream
        self.said = False
        self._lock = threading.Lock()

    def on_start(self, ev: event.Event) -> None:
        with self._lock:
            if self.said:
                return
            self.said = True
        print(MESSAGE, file=self.stream or sys.stderr, flush=True)

    def on_end(self, ev: event.Event) -> None:
        """Nothing: the line is said when compiling starts."""


_INSTALLED: list[CompileNotice] = []


def install() -> CompileNotice:
    """Register the notice for this process (once; a second call returns the first listener)."""
    if not _INSTALLED:
        notice = CompileNotice()
        event.register("numba:compile", notice)
        _INSTALLED.append(notice)
    return _INSTALLED[0]
