"""A run as an xarray Dataset or a pandas DataFrame (RunResult.to_xarray, RunResult.to_dataframe).

xarray is optional (``pip install "dpexp[xarray]"``: xarray and h5netcdf) and imported only here, when
asked for. Both views name and describe the signals as the run file does (dpexp.io.variables).
"""

from __future__ import annotations

from itertools import product

import numpy as np

from dpexp.io.variables import LABELS, unit_list, variables


def _xarray():
    try:
        import xarray
    except ImportError:
        raise ImportError("RunResult.to_xarray needs xarray: pip install 'dpexp[xarray]'") from None
    return xarray


def to_xarray(result, attrs: dict):
    """The run (a dpexp.io.store.RunResult) as an ``xarray.Dataset``: one variable per signal, named by
    its run-file path (``eta``, ``controller/theta``), with the file's dimensions (``time`` a
    coordinate, ``component`` and ``dof`` labelled), ``units`` / ``component_units`` and ``long_name``;
    ``attrs`` (the run file's root attributes) as its attributes, those that are str or numbers."""
    xr = _xarray()
    sig = result.signals
    found = variables(sig, result.units, set(result.constants) if result.constants else None)
    coords = {d: (d, np.array(labels, dtype=object)) for d, labels in LABELS.items()
              if any(d in v.dims for v in found.values())}
    if "time" in sig:
        coords["time"] = ("time", sig["time"], found["time"].attrs)
    data = {name: (var.dims, sig[name], var.attrs) for name, var in found.items() if name != "time"}
    attrs = {k: v for k, v in attrs.items() if isinstance(v, (str, int, float))}
    return xr.Dataset(data, coords=coords, attrs=attrs)


def to_dataframe(result):
    """The run's time series as a ``pandas.DataFrame`` indexed by ``time`` (s): one column per component,
    ``eta/north``, ``nu/surge``, ``controller/theta/surge/0``, ...; ``frame.attrs["units"]`` maps each
    column to its unit (pint-parseable; "" where the signal has none)."""
    import pandas as pd

    sig = result.signals
    found = variables(sig, result.units, set(result.constants) if result.constants else None)
    columns, units = {}, {}
    for name, var in found.items():
        if name == "time" or not var.dims or var.dims[0] != "time":
            continue
        data = np.asarray(sig[name]).reshape(sig[name].shape[0], -1)
        per = unit_list(result.units.get(name, ""))
        labels = [LABELS.get(d, range(n)) if len(LABELS.get(d, ())) == n else range(n)
                  for d, n in zip(var.dims[1:], sig[name].shape[1:], strict=True)]
        first = list(labels[0]) if labels else []
        for j, key in enumerate(product(*labels)):
            col = "/".join([name, *(str(k) for k in key)])
            columns[col] = data[:, j]
            if len(set(per)) == 1:
                units[col] = per[0]
            else:
                units[col] = per[first.index(key[0])] if key and len(per) == len(first) else ""
    frame = pd.DataFrame(columns, index=pd.Index(sig["time"], name="time"))
    frame.attrs["units"] = {"time": result.units.get("time", "s"), **units}
    return frame
