# The rig robustness campaign (rig-robustness.yaml: the same 1800 runs, the same draws) with the
# fault diagnosis watching but not acting: its healthy statistics for `pamctl fdi calibrate` and
# its false alarms (docs/fault-diagnosis.md "Calibration").
#   pamctl campaign scenarios/campaigns/rig-robustness-fdi.yaml -o results/rig-robustness-fdi
#   pamctl fdi calibrate results/rig-robustness-fdi -o fdi.yaml
name: rig-robustness-fdi
description: >
  The fault diagnosis on (fdi.enabled, not acting: fdi.act false) on every tracking controller on the PAM rig's filtered step sequence (scenarios/robustness/nominal.yaml)
  with muscles 30 % weaker to 30 % stronger than the model its actuator inverse uses, an unknown
  tip payload of up to 0.8 kg, the supply pressure off its nominal 4 bar, white angle noise of
  up to a few encoder counts, pressure-sensor noise, and up to 3 samples of measurement delay.
base: ../robustness/nominal.yaml
controllers: all
samples: 200
seed: 19
tolerance: 0.05
set:
  fdi.enabled: true
  fdi.act: false
parameters:
  - path: plant.muscle.force_scale
    uniform: [0.7, 1.3]
  - path: plant.payload
    uniform: [0.0, 0.8]
  - path: plant.supply_pressure
    normal: {mean: 4.0e5, std: 0.2e5, min: 3.4e5, max: 4.6e5}
  - path: sensors.noise_std
    log_normal: {median: 3.0e-4, sigma: 0.7, max: 2.0e-3}
  - path: sensors.pressure_noise_std
    uniform: [0, 3000]
  - path: sensors.delay
    choice: [0, 1, 2, 3]
