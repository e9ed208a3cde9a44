"""dpexp: an experiment runner for dynamic-positioning control of ships.

Public API: :func:`compose`, :func:`simulate`, :func:`load_run`, :func:`jonswap`, :class:`RunResult`.
The names are imported on first use (PEP 562), so that importing a subpackage (``dpexp.numerics``,
``dpexp.physics``, ...) does not import Hydra or the applications.
"""

from __future__ import annotations

from importlib import import_module

from dpexp._version import __version__

__all__ = ["compose", "simulate", "load_run", "jonswap", "RunResult", "__version__"]

_HOMES = {"compose": "dpexp.apps.api", "simulate": "dpexp.apps.api", "load_run": "dpexp.apps.api",
          "RunResult": "dpexp.io.store", "jonswap": "dpexp.physics.waves"}


def __getattr__(name: str) -> object:
    home = _HOMES.get(name)
    if home is None:
        raise AttributeError(f"module 'dpexp' has no attribute {name!r}")
    value = getattr(import_module(home), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
