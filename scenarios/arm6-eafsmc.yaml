# EAFSMC on a planar 6-link arm (n-DOF scaling, issue 7): 7^6 = 117 649 grid rules, evaluated
# sparsely (per-input threshold 1e-6 and rule threshold 1e-6: a few hundred rules per step).
name: arm6-eafsmc
description: EAFSMC, 6-link planar serial arm, filtered steps, sparse fuzzy basis
plant:
  type: serial
  links:   # uniform links; with very light distal links B0 = I under-estimates M^-1 and diverges
    - {length: 0.5, mass: 1.0}
    - {length: 0.5, mass: 1.0}
    - {length: 0.5, mass: 1.0}
    - {length: 0.5, mass: 1.0}
    - {length: 0.5, mass: 1.0}
    - {length: 0.5, mass: 1.0}
  gravity: false
  initial_q: [0.1, 0.1, 0.1, 0.1, 0.1, 0.1]
reference:
  type: steps
  hold: 5
  levels:
    - [0.3, 0, -0.3, 0]
    - [0, 0.3, 0, -0.3]
    - [0.2, -0.2, 0.2, -0.2]
    - [-0.2, 0.2, -0.2, 0.2]
    - [0.1, 0, -0.1, 0]
    - [0, 0.1, 0, -0.1]
controller:
  type: eafsmc
  B0: [[5, 0, 0, 0, 0, 0], [0, 5, 0, 0, 0, 0], [0, 0, 5, 0, 0, 0], [0, 0, 0, 5, 0, 0], [0, 0, 0, 0, 5, 0], [0, 0, 0, 0, 0, 5]]
  sparse_threshold: 1.0e-6
  sparse_rule_threshold: 1.0e-6
  log_lyapunov: false   # the V_j monitor reads all 4.9 M consequents per sample (see below)
metrics: {from: 2}
# Step time: see docs/performance.md (BM_EafsmcStepNdof/m:6/mode:2). Logging the Lyapunov
# monitor (ctrl.V*) costs a pass over all 117 649 x 42 consequents per sample, so with
# log_lyapunov: true a simulated second of this scenario takes seconds of wall time even though
# the controller step is ~30 us; it is off here.
