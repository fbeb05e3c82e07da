name: fault-supply-loss
description: Supply pressure lost (0 bar) from t = 6 s.
plant:
  type: pam-rig
sensors: {noise_std: 2.0e-4, noise_seed: 3}
controller:
  type: eafsmc
# The fault diagnosis (docs/fault-diagnosis.md) before the supervisor's limit checks.
fdi: {enabled: true}
faults:
  - {type: supply-loss, joint: 1, start: 6.0, value: 0.0}
