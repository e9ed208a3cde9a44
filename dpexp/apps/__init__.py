"""What the commands do: the public API (``api``), the Hydra app (``app``), single runs (``runner``,
``stream``), grids (``batch``), sweeps (``sweep``, ``sweepdir``, ``manifest``), the pre-check
(``precheck``, ``jobconfig``), ship import, the benchmark (``bench``) and the paper report (``report``).

May import every layer below (numerics, physics, control, config, core, io); only dpexp.cli is above it.
"""
