"""The variables of a run file (schema version 2): each dataset's dimensions, units and long name, and the
dimension scales that make the file readable as netCDF4 (``xarray.open_dataset(path, engine="h5netcdf")``).

Dimensions: ``time`` (the coordinate of every time series, /time itself), ``component`` (north, east, yaw:
earth-fixed position-like vectors such as eta), ``dof`` (surge, sway, yaw: body-frame velocities, forces,
and everything else with three degrees of freedom), ``dof_col`` (the columns of the 3x3 matrices M and D),
and index dimensions without coordinates (``wave``, ``basis``, ``rbf_input``, ``thruster``, else
``<dataset>_dim<i>``; netCDF's "dimension but not a variable"), one per other axis.

Units: ``units`` is one CF/pint-parseable string ("m", "N m", "rad/s", "1") wherever a variable has one
unit. A vector whose components differ (eta: m, m, rad) has no single unit, so it has no ``units``
attribute (pint-xarray and cf-xarray then leave it alone instead of failing on it) and
``component_units`` lists the unit of each component, in the order of its component axis.
:func:`split` turns those into one variable per component, each with its ``units``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

AXES = ("north", "east", "yaw")  # the component dimension (earth-fixed)
DOFS = ("surge", "sway", "yaw")  # the dof dimension (body frame)
LABELS = {"component": AXES, "dof": DOFS, "dof_col": DOFS}
_EARTH = {"m, m, rad", "m s, m s, rad s"}  # position-like vectors: earth-fixed components
_EARTH_NAMES = {"eta_wf", "observer/b_hat"}  # earth-fixed whatever their units (README, Physics)
_THRUSTER = {"actuators/thrust", "actuators/rpm", "actuators/thrust_max"}  # one value per thruster
_NOT_A_VARIABLE = "This is a netCDF dimension but not a netCDF variable.{:10d}"
LONG_NAMES = {
    "time": "time since the start of the run",
    "eta": "true low-frequency position and heading",
    "nu": "true low-frequency velocity",
    "eta_measured": "measured position and heading (low-frequency + wave-frequency + noise)",
    "controller/eta": "position and heading the control law used",
    "controller/nu": "velocity the control law used",
    "controller/alpha1_dot": "NN input part alpha1_dot",
    "controller/theta": "NN weights",
    "controller/delta_hat": "robust-term estimate",
    "controller/rbf_centers": "RBF centres",
    "controller/rbf_widths": "RBF widths",
    "tau": "commanded force and moment",
    "disturbance": "environmental force and moment d(t), body frame",
    "eta_wf": "wave-frequency motion superposed on the measurement",
    "waves/omega": "wave component frequency",
    "waves/direction": "wave component direction",
    "waves/amplitude": "wave component amplitude",
    "waves/phase": "wave component phase",
    "ship/M": "mass matrix M (rigid body + added mass; SI: kg, kg m, kg m^2)",
    "ship/D": "linear damping matrix D (SI: kg/s, kg m/s, kg m^2/s)",
    "actuators/tau_applied": "force and moment the actuators applied",
}


class Variable(NamedTuple):
    """A dataset's dimension names (one per axis) and its netCDF attributes."""

    dims: tuple[str, ...]
    attrs: dict


def unit_list(units: str) -> list[str]:
    """The per-component units of a dpexp units string ("m, m, rad" -> ["m", "m", "rad"])."""
    return [u.strip() for u in units.split(",")] if units.strip() else []


def _component_dim(name: str, units: str) -> str:
    return "component" if units in _EARTH or name in _EARTH_NAMES else "dof"


def _dims(name: str, shape: tuple, units: list[str], series: bool) -> tuple[str, ...]:
    """The dimension names of a dataset: time first for a time series, the component axis (the first
    after time, or a constant's last axis) where its length is the number of units, else index dims."""
    dims = ["time"] if series else []
    rest = shape[1:] if series else shape
    comp = 0 if series else len(rest) - 1
    stem = name.replace("/", "_")
    for i, n in enumerate(rest):
        if len(units) == n == 3 and i == comp:
            dims.append(_component_dim(name, ", ".join(units)))
        elif name.startswith("waves/"):
            dims.append("wave")
        elif (name == "controller/theta" and i == len(rest) - 1) or (name.startswith("controller/rbf_")
                                                                        and i == 0):
            dims.append("basis")
        elif name == "controller/rbf_centers":
            dims.append("rbf_input")
        elif name in _THRUSTER and i == len(rest) - 1:
            dims.append("thruster")
        elif name.startswith("ship/") and rest == (3, 3):
            dims.append(("dof", "dof_col")[i])
        else:
            dims.append(f"{stem}_dim{i + int(series)}")
    return tuple(dims)


def describe(name: str, shape: tuple, units: str, series: bool) -> Variable:
    """The :class:`Variable` of the dataset ``name`` of ``shape`` with dpexp ``units``; ``series``: a time
    series (its first axis is time)."""
    parts = unit_list(units)
    attrs: dict = {"long_name": LONG_NAMES.get(name, name.replace("/", " ").replace("_", " "))}
    if len(set(parts)) == 1:
        attrs["units"] = parts[0]
    elif parts:
        attrs["component_units"] = parts
    return Variable(_dims(name, shape, parts, series), attrs)


def variables(signals: dict[str, np.ndarray], units: dict[str, str],
              constants: set[str] | None = None) -> dict[str, Variable]:
    """The :class:`Variable` of every signal. A time series is a signal whose first axis is as long as
    ``time``, unless it is named in ``constants`` (without them: unless under waves/ or ship/)."""
    n = signals["time"].shape[0] if "time" in signals else -1
    out, sizes = {}, {}
    for name, data in signals.items():
        static = name in constants if constants is not None else name.split("/")[0] in ("waves", "ship")
        series = name == "time" or (data.ndim >= 1 and data.shape[0] == n and not static)
        var = describe(name, data.shape, units.get(name, "s" if name == "time" else ""), series)
        dims = list(var.dims)
        for i, (dim, size) in enumerate(zip(dims, data.shape, strict=True)):
            if sizes.setdefault(dim, size) != size or dim in dims[:i]:  # a dimension has one length
                dims[i] = f"{name.replace('/', '_')}_dim{i}"
                sizes[dims[i]] = size
        out[name] = Variable(tuple(dims), var.attrs)
    return out


def scales(variables: dict[str, Variable], signals: dict[str, np.ndarray]) -> dict[str, tuple]:
    """The dimension-scale datasets to create besides /time: name -> (data, netCDF NAME or None).
    A labelled dimension (component, dof) holds its labels; an index dimension holds zeros and netCDF's
    "not a variable" NAME."""
    sizes: dict[str, int] = {}
    for name, var in variables.items():
        for dim, n in zip(var.dims, signals[name].shape, strict=True):
            sizes.setdefault(dim, n)
    out = {}
    for dim, n in sizes.items():
        if dim == "time" and "time" in signals:
            continue
        if dim in LABELS and n == 3:
            out[dim] = (np.array(LABELS[dim], dtype=object), None)
        else:
            out[dim] = (np.zeros(n, dtype="f4"), _NOT_A_VARIABLE.format(n))
    return out


def file_units(attrs) -> str:
    """The dpexp units string of a dataset's attributes (``units``, or ``component_units`` joined)."""
    if "units" in attrs:
        return str(attrs["units"])
    return ", ".join(str(u) for u in np.atleast_1d(attrs.get("component_units", [])))


def split(ds):
    """An xarray Dataset with every variable that has ``component_units`` split into one variable per
    component (``eta`` -> ``eta_north``, ``eta_east``, ``eta_yaw``), each with its own ``units``: what
    ``ds.pint.quantify()`` (pint-xarray) or cf-xarray need. Other variables are kept as they are."""
    out = ds.copy()
    for name in list(ds.data_vars):
        var = ds[name]
        units = var.attrs.get("component_units")
        dim = next((d for d in var.dims if d in ds.coords and ds.sizes[d] == len(np.atleast_1d(units))),
                   None) if units is not None else None
        if dim is None:
            continue
        for label, unit in zip(ds[dim].values, np.atleast_1d(units), strict=True):
            part = var.sel({dim: label}, drop=True)
            part.attrs = {**{k: v for k, v in var.attrs.items() if k != "component_units"},
                          "units": str(unit), "long_name": f"{var.attrs.get('long_name', name)}, {label}"}
            out[f"{name}_{label}"] = part
        out = out.drop_vars(name)
    return out
