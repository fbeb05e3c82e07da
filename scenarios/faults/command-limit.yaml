name: fault-command-limit
description: The valve of joint 1 only opens +-0.15 V around centre from t = 4 s (a long saturation).
plant:
  type: pam-rig
sensors: {noise_std: 2.0e-4, noise_seed: 3}
controller:
  type: eafsmc
# The fault diagnosis (docs/fault-diagnosis.md) before the supervisor's limit checks.
fdi: {enabled: true}
faults:
  - {type: command-limit, joint: 1, start: 4.0, value: 0.15}
