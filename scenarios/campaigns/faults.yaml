# The fault campaign (issue 34, docs/campaigns.md "Fault campaigns", docs/fault-diagnosis.md "The
# fault campaign"): every fault kind the rig model has at three magnitudes (the middle one is the
# scenarios/faults/ example's), each at a random onset in [4, 8] s, under the tracking controllers
# and the sensing noise a rig has; and healthy runs (type none) for the false alarms. The base is
# the nominal rig with the fault diagnosis on.
#   pamctl campaign scenarios/campaigns/faults.yaml -o results/faults
name: faults
description: >
  The fault diagnosis on the PAM rig (scenarios/robustness/nominal.yaml, fdi on, acting): 11 fault kinds
  x 3 magnitudes (encoder dropout and stuck have none) and healthy runs, onset uniform in [4, 8] s, under
  EAFSMC, SMC, STA, FSMC and PID, with the angle and pressure noise of the rig robustness campaign drawn per sample.
base: ../robustness/nominal.yaml
controllers: [eafsmc, smc, sta, fsmc, pid]
samples: 60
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
# Run order: controller fastest, then the sample, then the fault point (the cases in this order,
# each case's magnitudes in list order). Each case's onset is drawn per sample: the same for its
# three magnitudes and every controller.
faults:
  - {type: none}
  - {type: encoder-dropout, joint: 1, onset: {uniform: [4, 8]}}
  - {type: encoder-stuck, joint: 2, onset: {uniform: [4, 8]}}
  - {type: encoder-slip, joint: 1, values: [0.005, 0.02, 0.05], onset: {uniform: [4, 8]}}
  - {type: encoder-gain, joint: 2, values: [0.003, 0.01, 0.03], onset: {uniform: [4, 8]}}
  - {type: valve-stuck, joint: 1, values: [6, 7, 8], onset: {uniform: [4, 8]}}
  - {type: valve-blockage, joint: 1, values: [0.5, 0.2, 0.05], onset: {uniform: [4, 8]}}
  - {type: command-limit, joint: 1, values: [0.3, 0.15, 0.05], onset: {uniform: [4, 8]}}
  - {type: muscle-leak, joint: 1, muscle: agonist, values: [3.0e-10, 1.0e-9, 3.0e-9], ramp: 2, onset: {uniform: [4, 8]}}
  - {type: muscle-burst, joint: 1, muscle: antagonist, values: [1.0e-8, 2.75e-8, 5.0e-8], onset: {uniform: [4, 8]}}
  - {type: supply-loss, joint: 1, values: [2.0e5, 1.0e5, 0], onset: {uniform: [4, 8]}}
  - {type: coupling-backlash, joint: 1, values: [0.02, 0.05, 0.1], onset: {uniform: [4, 8]}}
