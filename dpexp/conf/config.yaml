# dpexp root config: the paper's Example 1 set-up (Hu, Du & Krstic 2019, Sec. 4.1) is the default run.
defaults:
  - _self_
  - ship: supply
  - sea: state2
  - sensors: paper
  - controller: proposed
  - actuators: ideal    # ideal: the law's force applied exactly (the paper's set-up)
  - observer: none      # none (the paper's set-up) | passive: Fossen & Strand's DP observer
  - sim: default
  - experiment: null    # experiment=example1 | example2 (experiment files list only what they change)
  - grid: null          # grid=NAME: a batched gain grid inside one job (dpexp/conf/grid/)
  - capability: null    # capability=default: a DP capability study's settings (dpexp/conf/capability/)
  - tune: null          # tune=NAME: an Optuna study's settings (dpexp tune; dpexp/conf/tune/)

objective: null         # a metric (or a sum, a+b) the job returns to a Hydra sweeper (dpexp run objective=...)

paths:
  runs: runs            # relative to the working directory

store:
  compression: gzip     # gzip: shuffle + deflate 1 where it pays (1000 s run: 1.66 MB -> about 0.7 MB) | lzf | none

hydra:
  run:
    dir: ${paths.runs}/${now:%Y-%m-%d}/${now:%H-%M-%S-%f}   # microseconds: two runs never share one
  sweep:
    dir: ${paths.runs}/multirun/${now:%Y-%m-%d}/${now:%H-%M-%S-%f}   # resolved once by dpexp run -m
    subdir: ${hydra.job.num}
  job:
    chdir: false
  callbacks:
    sweep_table:
      _target_: dpexp.apps.sweep.SweepTableCallback
