# A two-objective study: the mean position deviation against the control energy in surge and sway,
# over the K1 and K2 scales and the dead-zone scale of the proposed law; a run that does not settle
# within 600 s is infeasible. NSGA-II (sampler: auto with several objectives); the Pareto set goes to
# pareto.csv and pareto/trial_<n>.yaml.
study: deviation_energy
params:
  controller:
    K1_scale: {low: 0.5, high: 4.0, log: true}
    K2_scale: {low: 0.25, high: 4.0, log: true}
    dead_zone_scale: {low: 0.0, high: 4.0}
objectives:
  - {metric: mean_abs_north+mean_abs_east, direction: minimize}        # m
  - {metric: control_energy_surge+control_energy_sway, direction: minimize}   # N^2 s
constraints:
  - {metric: settling_time, max: 600.0}
n_trials: 128
batch: 16
sampler: auto
seed: 0
seeds: 1
out: ${paths.runs}/tune/${tune.study}
storage: null
stale_after: 3600.0
