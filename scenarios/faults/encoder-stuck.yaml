name: fault-encoder-stuck
description: Joint 2 encoder freezes at its last reading from t = 6 s while the reference moves.
plant:
  type: pam-rig
sensors: {noise_std: 2.0e-4, noise_seed: 3}
controller:
  type: eafsmc
# The fault diagnosis (docs/fault-diagnosis.md) before the supervisor's limit checks.
fdi: {enabled: true}
faults:
  - {type: encoder-stuck, joint: 2, start: 6.0}
