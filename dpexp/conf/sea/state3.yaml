# Sea state 3 of the paper's Example 2 (Hu et al. 2019, Sec. 4.1).
name: state3
waves:
  enabled: true
  hs: 0.55                # m (Sec. 4.1)
  omega_p: 0.92           # rad/s (Sec. 4.1)
  direction: 35.0         # deg, mean direction of propagation (Sec. 4.1)
  alpha: mss              # mss: 5/16 Hs^2 wp^4/g^2 (today's MSS) | paper: 0.2 (MSS of the paper's time)
  gamma: null             # null: the DNV rule (gives 1 for this sea, README physics)
  n_freq: 20              # MSS DP template: 20 frequencies x 10 directions
  n_dir: 10
  spreading_s: 2          # cos^2s spreading, s = 2 (MSS)
  spread: true
  cutoff: corrected       # mss (MSS's 256x energy-limit defect) | corrected | none
  rao_method: complex     # complex: Re/Im interpolation in heading | mss: amplitude and phase
  drift_method: interp    # interp: linear in heading | mss_floor: MSS floors to the 10 deg grid
  newman: false           # true: slowly varying drift by Newman's approximation
  heading_step: 1.0       # deg, grid of the precomputed relative-heading tables
current:
  speed: 0.1              # m/s (Sec. 4.1)
  direction: 350.0        # deg, the direction the current flows towards (Sec. 4.1)
wind:
  speed: 2.65             # m/s (Sec. 4.1)
  direction: 30.0         # deg, "mean wind angle" (Sec. 4.1)
  convention: towards     # towards | from: the paper does not say which; see README, physics
bias:
  enabled: true
  b0: [10.0, 10.0, 100.0]        # kN, kN, kN m, earth-fixed b(0) (Sec. 4.1)
  T: [1000.0, 1000.0, 1000.0]    # s, Markov time constants (Fossen & Strand 1999; a dpexp choice)
  std: [1.0, 1.0, 10.0]          # kN, kN, kN m: stationary standard deviation (a dpexp choice)
