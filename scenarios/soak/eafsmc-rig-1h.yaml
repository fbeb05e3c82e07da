name: soak-eafsmc-rig-1h
description: >
  One simulated hour of EAFSMC on the PAM rig with sensor noise (issue 8 soak): a slow
  sinusoid on both joints, seeded noise on the angles and pressures, the log decimated to one
  row per second so memory stays flat. Run with `pamctl soak scenarios/soak/eafsmc-rig-1h.yaml`.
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
  # A guard only: the rig set's sigma-leakage keeps max |theta| at 66-75 over the hour (before
  # issue 16, with premise gain 1 and no leakage, theta_f drifted 314 -> 376 -> 450 at
  # 60 s / 600 s / 1 h and sat at this box). B-hat is bounded by its own projection.
  projection: {theta_f_max: 400, theta_h_max: 0.1}
simulation:
  duration: 3600
  log_every: 1000
metrics: {from: 10}
