# The paper's simulation study, classical SMC (SPEC §2-4; paper eq 10/19, Figures 4-7).
# Every key below is the built-in default; `pamctl run` without a file runs exactly this.
name: paper-steps
description: SMC on the paper's filtered step sequence (Figures 4-7)
plant:
  type: two-link
  P1: 1            # m1 l^2, true value
  P2: 2            # m2 l^2, true value
  length: 1        # l [m] (gravity and kinematics only)
  gravity: false   # horizontal plane, as in the paper
  g: 9.81
  initial_q: [0.5, 0.5]   # rad
  initial_dq: [0, 0]      # rad/s
reference:
  type: steps      # filtered unit-step sequence, W(s) = K/(s^2 + a1 s + a0)
  prefilter: {gain: 4, a1: 4, a0: 4}   # erratum E2: K = 4 (unit DC gain)
  hold: 5          # s per level
  levels:
    - [1, 0, -1, 0]   # joint 1 [rad]
    - [0, 1, 0, -1]   # joint 2 [rad]
  initial: [0, 0]  # filter output at t = 0
controller:
  type: smc
  lambda: [2, 2]          # = prefilter bandwidth
  A: [1, 1]
  K: [45, 21]             # from `pamctl select-k` (paper: |df| <= 45, 21)
  switching: saturation   # sign (eq 10) | saturation (eq 19)
  boundary_layer: [0.05, 0.05]   # Phi; the paper prints none. 0.05 chatters at 1 ms, 0.2 does not
  estimate: {P1: 1.5, P2: 3, length: 1, gravity: false, g: 9.81}
simulation:
  duration: 20        # s
  period: 0.001       # control period Ts [s]
  integrator: rk4     # rk4 (fixed step) | dopri5 (adaptive)
  substeps: 4         # RK4 steps per control period (1..10 give the same metrics to 4 digits)
  abs_tol: 1.0e-9     # dopri5 only, >= 1e-14
  rel_tol: 1.0e-9     # dopri5 only, in [1e-12, 1]
  divergence_limit: 1000   # |q|, |dq| beyond this abort the run
  error_limit: 3.141592653589793   # |q - qd| [rad] beyond this aborts the run (divergence)
  log_every: 1        # log every n-th sample (long runs)
  # max_log_mib: 2048 # a run whose log would take more memory [MiB] is refused before it starts
metrics:
  from: 2      # s: window after the first transient
  to: 20
  hf_cutoff: 5 # Hz, for the high-frequency ratio of tau
