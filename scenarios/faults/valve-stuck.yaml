name: fault-valve-stuck
description: Joint 1 valve spool sticks at 7 V from t = 6 s.
plant:
  type: pam-rig
sensors: {noise_std: 2.0e-4, noise_seed: 3}
controller:
  type: eafsmc
# The fault diagnosis (docs/fault-diagnosis.md) before the supervisor's limit checks.
fdi: {enabled: true}
faults:
  - {type: valve-stuck, joint: 1, start: 6.0, value: 7.0}
