name: fault-muscle-burst
description: >-
  Joint 1's agonist muscle bursts at t = 6 s: an orifice to atmosphere as large as the valve's
  fully open edge (2.75e-8 m^3/(s Pa)).
plant:
  type: pam-rig
sensors: {noise_std: 2.0e-4, noise_seed: 3}
controller:
  type: eafsmc
# The fault diagnosis (docs/fault-diagnosis.md) before the supervisor's limit checks.
fdi: {enabled: true}
faults:
  - {type: muscle-burst, joint: 1, muscle: agonist, start: 6.0}
