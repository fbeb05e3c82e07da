name: fault-coupling-backlash
description: Joint 1's pulley coupling works loose at t = 6 s, a dead band of 0.05 rad (about 3 degrees).
plant:
  type: pam-rig
sensors: {noise_std: 2.0e-4, noise_seed: 3}
controller:
  type: eafsmc
# The fault diagnosis (docs/fault-diagnosis.md) before the supervisor's limit checks.
fdi: {enabled: true}
faults:
  - {type: coupling-backlash, joint: 1, start: 6.0, value: 0.05}
