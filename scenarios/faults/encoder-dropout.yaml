name: fault-encoder-dropout
description: Joint 1 encoder delivers no reading (NaN) from t = 6 s.
plant:
  type: pam-rig
sensors: {noise_std: 2.0e-4, noise_seed: 3}
controller:
  type: eafsmc
# The fault diagnosis (docs/fault-diagnosis.md) before the supervisor's limit checks.
fdi: {enabled: true}
faults:
  - {type: encoder-dropout, joint: 1, start: 6.0, end: 6.5}
