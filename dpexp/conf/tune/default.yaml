# The default study (README "Tuning"): the K1 and K2 scales of the proposed law on Example 1 (the root
# config's defaults), for the paper's settling time of about 90 s (Hu et al. 2019, Table 1: 90 s). The
# printed gains (both scales 1) settle in 166 s in dpexp (README, known facts).
study: example1_settling
params:                       # config keys (nested) -> a range {low, high, log, step, type: float | int}
  controller:                 # or {choices: [...]}; on the command line tune.params.controller.K1_scale.low=1
    K1_scale: {low: 0.5, high: 4.0, log: true}
    K2_scale: {low: 0.25, high: 4.0, log: true}
objectives:                   # one: a single-objective study; several: a Pareto front (NSGA-II)
  - {metric: settling_time, direction: minimize, target: 90.0}   # target: minimise |settling_time - 90 s|
constraints: []               # e.g. [{metric: settling_time, max: 300}]: never settling is infeasible
n_trials: 64                  # the study's total; a rerun with more adds trials up to it
batch: 8                      # trials asked at once, their runs side by side on all cores
sampler: auto                 # auto: tpe for one objective, nsga2 for several | tpe | nsga2 | random
seed: 0                       # the sampler's seed
seeds: 1                      # runs per trial (sim.seed, sim.seed + 1, ...), metrics averaged
out: ${paths.runs}/tune/${tune.study}  # study.db, trials/, trials.csv, best.yaml, the figures
storage: null                 # null: sqlite:///<out>/study.db | any Optuna RDB URL (postgresql://...)
stale_after: 3600.0           # s: a trial another machine left running this long is failed and asked again
