name: rig-fsmc
description: >
  fsmc's rig gains by pamctl tune (issue 20): CMA-ES (150 evaluations, the current defaults in its first generation), the worst of
  three 20 s step runs on the PAM rig model (nominal; muscles 20 % weaker with a 0.5 kg
  payload; two encoder counts of angle noise, two samples of delay and 3.7 bar supply) of the
  summed per-joint RMSE plus 1e-7 x the valve commands' total variation [V] (chattering costs).
  Held out: stronger and lighter, weaker and heavier, noisier.
controller: fsmc
base: ../robustness/nominal.yaml
parameters:
  - {key: lambda, min: 2, max: 80, scale: log}
  - {key: G_s, min: 0.2, max: 20, scale: log}
  - {key: G_u, min: 0.25, max: 25, scale: log, per_joint: true}
cases:
  - {name: nominal, set: {sensors.noise_seed: 1}}
  - {name: weak-heavy, set: {plant.muscle.force_scale: 0.8, plant.payload: 0.5, sensors.noise_seed: 2}}
  - {name: noisy-late, set: {sensors.noise_std: 8.7e-4, sensors.delay: 2, plant.supply_pressure: 3.7e5, sensors.noise_seed: 3}}
held_out:
  - {name: strong-light, set: {plant.muscle.force_scale: 1.2, plant.payload: 0.1, sensors.noise_seed: 7}}
  - {name: weaker-heavier, set: {plant.muscle.force_scale: 0.75, plant.payload: 0.8, plant.supply_pressure: 3.6e5, sensors.noise_seed: 8}}
  - {name: noisier, set: {sensors.noise_std: 1.3e-3, sensors.delay: 3, sensors.pressure_noise_std: 2000, sensors.noise_seed: 9}}
objective:
  over: worst
  terms:
    - {metric: rmse, weight: 1}
    - {metric: tv, weight: 1.0e-7}
constraints: {no_abort: true, no_safe_state: true}
budget: {evaluations: 150}
algorithm: pagmo:cmaes
seed: 20
