name: fault-muscle-leak
description: >-
  Joint 1's agonist muscle starts leaking at t = 6 s; the hole grows over 2 s to a sonic
  conductance of 1e-9 m^3/(s Pa) (0.1 dm^3/(s bar): about a 1 mm hole).
plant:
  type: pam-rig
sensors: {noise_std: 2.0e-4, noise_seed: 3}
controller:
  type: eafsmc
# The fault diagnosis (docs/fault-diagnosis.md) before the supervisor's limit checks.
fdi: {enabled: true}
faults:
  - {type: muscle-leak, joint: 1, muscle: agonist, start: 6.0, value: 1.0e-9, ramp: 2.0}
