name: soak-eafsmc-rig-1h
description: >
  One simulated hour of EAFSMC on the PAM rig with sensor noise (issue 8 soak): a slow
  sinusoid on both joints, seeded noise on the angles and pressures, the log decimated to one
  row per 0.1 s so memory stays flat. Run with `pamctl soak scenarios/soak/eafsmc-rig-1h.yaml`.
plant:
  type: pam-rig
reference:
  type: sinusoid
  offset: [0.0, 0.0]
  amplitude: [0.6, 0.6]
  frequency: [0.1, 0.13]
  phase: [1.5708, 0.0]
sensors: {noise_std: 5.0e-4, pressure_noise_std: 1000, noise_seed: 2026}
controller:
  type: eafsmc
simulation:
  duration: 3600
  log_every: 100
metrics: {from: 10}
