name: fault-encoder-gain
description: Joint 2's encoder gain drifts from t = 6 s at 1 % per second (1.1 after 10 s).
plant:
  type: pam-rig
sensors: {noise_std: 2.0e-4, noise_seed: 3}
controller:
  type: eafsmc
# The fault diagnosis (docs/fault-diagnosis.md) before the supervisor's limit checks.
fdi: {enabled: true}
faults:
  - {type: encoder-gain, joint: 2, start: 6.0, value: 0.01}
