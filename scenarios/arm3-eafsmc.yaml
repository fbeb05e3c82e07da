# EAFSMC on a planar 3-link arm (n-DOF scaling, issue 7): filtered steps on every joint.
# 343 grid rules; the sparse basis keeps ~56 of them per step (threshold 1e-6).
name: arm3-eafsmc
description: EAFSMC, 3-link planar serial arm (point masses at the tips), filtered steps
plant:
  type: serial
  links:
    - {length: 1.0, mass: 1.0}
    - {length: 0.8, mass: 1.0}
    - {length: 0.5, mass: 0.5}
  gravity: false
  initial_q: [0.2, 0.2, 0.2]
reference:
  type: steps
  hold: 5
  levels:
    - [0.5, 0, -0.5, 0]
    - [0, 0.5, 0, -0.5]
    - [0.3, -0.3, 0.3, -0.3]
controller:
  type: eafsmc
  B0: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
  sparse_threshold: 1.0e-6
metrics: {from: 5}
