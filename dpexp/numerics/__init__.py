"""Building blocks of every compiled component: the declared layouts of packed vectors (``layout``),
the component contract (``component``: ``Signal``, ``load_component``), angle helpers for kernels
(``angles``), borrowed array views (``borrow``) and numba caches keyed on their sources (``jitcache``).

A component module (a law of a user's own, for example) takes what it needs from here:
``from dpexp.numerics import Layout, Signal, wrap``. ``wrap`` loads numba on first use.

The bottom layer: imports nothing from dpexp above it.
"""

from __future__ import annotations

from typing import Any

from dpexp.numerics.component import Signal
from dpexp.numerics.layout import Layout

__all__ = ["Layout", "Signal", "wrap"]


def __getattr__(name: str) -> Any:
    if name == "wrap":
        from dpexp.numerics.angles import wrap

        return wrap
    raise AttributeError(f"module 'dpexp.numerics' has no attribute {name!r}")
