name: fault-encoder-slip
description: Joint 1's encoder slips at t = 6 s and reads 0.02 rad (about 46 counts) low from then on.
plant:
  type: pam-rig
sensors: {noise_std: 2.0e-4, noise_seed: 3}
controller:
  type: eafsmc
# The fault diagnosis (docs/fault-diagnosis.md) before the supervisor's limit checks.
fdi: {enabled: true}
faults:
  - {type: encoder-slip, joint: 1, start: 6.0, value: 0.02}
