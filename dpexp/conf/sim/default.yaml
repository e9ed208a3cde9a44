# Simulation settings (Hu et al. 2019, Sec. 4.1: initial state; MSS DP template: RK4, 0.05 s)
duration: 1000.0         # s
dt: 0.05                 # s, fixed RK4 step (MSS DP MotionRAO template)
log_dt: 0.5              # s, logging interval (a multiple of dt)
seed: 0
eta0: [20.0, 20.0, 10.0] # m, m, deg  (Hu et al. 2019, Sec. 4.1)
nu0: [0.0, 0.0, 0.0]     # m/s, m/s, deg/s (Hu et al. 2019, Sec. 4.1)
eta_d: [0.0, 0.0, 0.0]   # m, m, deg: the set-point (Hu et al. 2019, Sec. 4.1)
settle_band: [3.0, 3.0, 1.0]   # m, m, deg: the settling band of Table 1 (Hu et al. 2019)
max_position: 10000.0    # m: |x| or |y| beyond this is a divergence
max_velocity: 50.0       # m/s (and rad/s for r): beyond this is a divergence
progress: auto           # auto | on | off: a progress bar for runs that take more than a few seconds
batch: auto              # points integrated together in one lockstep batch (grids, Monte Carlo, capability,
                         # tune): auto (16, fewer for long runs) | off | a number
