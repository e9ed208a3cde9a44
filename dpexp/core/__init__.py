"""The closed loop: the compiled loop (``loop``) and its driver (``engine``), a validated config packed
for it (``problem``), the plain numpy reference loop (``reference``) and the metrics of a run.

May import dpexp.numerics, dpexp.physics, dpexp.control and dpexp.config.
"""
