# The smallest campaign: what the tests and a first-time user run (a few seconds on 2 cores).
# Three controllers on the paper's two-link arm over a short step, the plant's parameters and the
# sensor noise drawn per sample: 3 controllers x 6 samples = 18 runs.
name: smoke
description: >
  Smoke campaign: SMC, STA and EAFSMC on a 4 s paper-steps run with the true plant parameters
  P1, P2 off by up to 20 % and white angle noise, 6 samples each.
base: paper-steps
controllers: [smc, sta, eafsmc]
samples: 6
seed: 2026
tolerance: 0.05
set:
  simulation.duration: 4
  metrics.from: 1
parameters:
  - path: plant.P1
    uniform: [0.8, 1.2]
  - path: plant.P2
    normal: {mean: 2.0, std: 0.2, min: 1.6, max: 2.4}
  - path: sensors.noise_std
    log_normal: {median: 1.0e-4, sigma: 0.5, max: 1.0e-3}
