name: fault-valve-blockage
description: Joint 1's valve is 80 % blocked from t = 6 s (its metering edges keep 20 % of their conductance).
plant:
  type: pam-rig
sensors: {noise_std: 2.0e-4, noise_seed: 3}
controller:
  type: eafsmc
# The fault diagnosis (docs/fault-diagnosis.md) before the supervisor's limit checks.
fdi: {enabled: true}
faults:
  - {type: valve-blockage, joint: 1, start: 6.0, value: 0.2}
