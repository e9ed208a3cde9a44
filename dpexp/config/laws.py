"""The control law a config selects: the component module (dpexp.numerics.component) that
``controller.component`` names, or the built-in law of ``controller.name``, and its packed vectors,
checked against the layouts it declares."""

from __future__ import annotations

from typing import Any

import numpy as np

from dpexp.numerics.component import Component, ComponentError, Ship, load_component

# The built-in laws: controller.name -> its component module (the YAML's ``component`` may say the same).
CONTROLLERS: dict[str, str] = {
    "proposed": "dpexp.control.proposed_law",
    "baseline": "dpexp.control.baseline_law",
    "open_loop": "dpexp.control.open_loop",
}


def law_spec(name: Any, component: Any) -> str:
    """The module a controller entry names: ``component`` if set, else the built-in law ``name``.

    Raises
    ------
    ComponentError
        Neither is usable (one line naming controller.name and the allowed values).
    """
    if component not in (None, ""):
        return component
    if isinstance(name, str) and name in CONTROLLERS:
        return CONTROLLERS[name]
    raise ComponentError(f"controller.name: {name!r} is not allowed; allowed: {', '.join(CONTROLLERS)}, or "
                         "a law of your own named by controller.component (README, 'Your own control law')")


def law_of(ctl: Any) -> Component:
    """The component of a typed controller config."""
    return load_component(law_spec(ctl.name, ctl.component))


def packed(ctl: Any, M: Any, D: Any, dt: float) -> tuple[Component, np.ndarray, np.ndarray, dict]:
    """The law's component, parameter vector, initial state and tail sizes (its ``pack``), each vector
    checked against its layout (ComponentError, one line, otherwise)."""
    comp = law_of(ctl)
    where = f"controller.component: {comp.spec}"
    try:
        out = comp.pack(ctl, Ship(np.array(M, float), np.array(D, float), float(dt)))
        params, x0 = (np.ascontiguousarray(np.asarray(v, dtype=float)) for v in out[:2])
        tails = dict(out[2]) if len(out) > 2 else {}
        for name, vec in (("PARAMS", params), ("STATE", x0)):
            want = getattr(comp, name).size(**tails.get(name, {}))
            if vec.ndim != 1 or vec.shape[0] != want:
                raise ComponentError(f"{where}: pack gave {name} of shape {vec.shape}; its layout holds "
                                     f"{want}")
        comp.WORK.size(**tails.get("WORK", {}))
    except ComponentError:
        raise
    except Exception as err:  # noqa: BLE001 - a user's pack, in one line
        raise ComponentError(f"{where}: pack failed: {type(err).__name__}: {err}") from None
    return comp, params, x0, tails


def law_sizes(cfg: Any) -> tuple[int, int]:
    """(logged work entries, state size) of the law of a typed config: the law's share of the log."""
    comp, _, x0, tails = packed(cfg.controller, cfg.ship.M, cfg.ship.D, cfg.sim.dt)
    wt = tails.get("WORK", {})
    absent = comp.absent(cfg.controller)
    logged = sum(comp.WORK.width(sig.field or name, **wt) for name, sig in comp.SIGNALS.items()
                 if sig.of == "work" and name not in absent)
    return logged, x0.shape[0]
