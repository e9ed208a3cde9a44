"""Files: atomic writes and locks (``atomic``), the HDF5 writer (``h5writer``), run files and metrics.json
(``store``), their netCDF4 variables (``variables``: dimensions, units, long names), provenance
(``provenance``), a run as xarray or pandas (``frames``), and write faults and exit codes (``faults``).

May import the layers below: dpexp.numerics, dpexp.physics, dpexp.control, dpexp.config and dpexp.core.
"""
