# The fault campaign in small (scenarios/campaigns/faults.yaml): every fault kind at its middle
# magnitude and healthy runs, onset uniform in [4, 8] s, EAFSMC, SMC and STA, 8 noise draws:
# 12 x 3 x 8 = 288 runs, well under a minute on 2 cores. For the tests and a quick look.
#   pamctl campaign scenarios/campaigns/faults-small.yaml -o results/faults-small
name: faults-small
description: >
  The fault campaign in small: 11 fault kinds at their middle magnitude and healthy runs on the PAM rig
  (fdi on, acting), onset uniform in [4, 8] s, EAFSMC, SMC and STA, 8 draws of the angle and pressure noise.
base: ../robustness/nominal.yaml
controllers: [eafsmc, smc, sta]
samples: 8
seed: 34
tolerance: 0.05
set:
  simulation.duration: 12
  fdi.enabled: true
parameters:
  - path: sensors.noise_std
    log_normal: {median: 3.0e-4, sigma: 0.7, max: 2.0e-3}
  - path: sensors.pressure_noise_std
    uniform: [0, 3000]
faults:
  - {type: none}
  - {type: encoder-dropout, joint: 1, onset: {uniform: [4, 8]}}
  - {type: encoder-stuck, joint: 2, onset: {uniform: [4, 8]}}
  - {type: encoder-slip, joint: 1, values: [0.02], onset: {uniform: [4, 8]}}
  - {type: encoder-gain, joint: 2, values: [0.01], onset: {uniform: [4, 8]}}
  - {type: valve-stuck, joint: 1, values: [7], onset: {uniform: [4, 8]}}
  - {type: valve-blockage, joint: 1, values: [0.2], onset: {uniform: [4, 8]}}
  - {type: command-limit, joint: 1, values: [0.15], onset: {uniform: [4, 8]}}
  - {type: muscle-leak, joint: 1, muscle: agonist, values: [1.0e-9], ramp: 2, onset: {uniform: [4, 8]}}
  - {type: muscle-burst, joint: 1, muscle: antagonist, values: [2.75e-8], onset: {uniform: [4, 8]}}
  - {type: supply-loss, joint: 1, values: [1.0e5], onset: {uniform: [4, 8]}}
  - {type: coupling-backlash, joint: 1, values: [0.05], onset: {uniform: [4, 8]}}
