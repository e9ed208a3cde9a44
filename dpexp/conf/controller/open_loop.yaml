# A constant commanded force and moment, for identification and open-loop checks.
name: open_loop
component: dpexp.control.open_loop   # the law's module (dpexp/numerics/component.py: the contract)
tau: [0.0, 0.0, 0.0]             # N, N, N m
