name: rig-eafsmc
description: >
  eafsmc's rig gains by pamctl tune (issue 20, again in issue 32): CMA-ES (200 evaluations, seed
  21, the earlier defaults in its first generation) over lambda, chi_f, the premise gain, chi_h and
  the sigma-leakage rate; the worst of four 20 s step runs on the PAM rig model (nominal; muscles
  20 % weaker with a 0.5 kg payload; two encoder counts of angle noise, two samples of delay and
  3.7 bar supply; three counts, three samples of delay and pressure-sensor noise) of the summed
  per-joint RMSE plus 1e-7 x the valve commands' total variation [V] (chattering costs). Held
  out: stronger and lighter, weaker and heavier, noisier (another noise seed than the tuning
  case's). Its result is not adopted as the defaults: the noise study's sinusoid at 3 counts
  chatters with it (docs/tuning.md, "EAFSMC on the rig, again").
controller: eafsmc
base: ../robustness/nominal.yaml
parameters:
  - {key: lambda, min: 0.5, max: 20, scale: log}
  - {key: chi_f, min: 50, max: 10000, scale: log}
  - {key: premise_gain, min: 0.05, max: 2, scale: log}
  - {key: chi_h, min: 0.002, max: 20, scale: log}
  - {key: adaptation.leakage_rate, min: 0.0001, max: 0.1, scale: log}
cases:
  - {name: nominal, set: {sensors.noise_seed: 1}}
  - {name: weak-heavy, set: {plant.muscle.force_scale: 0.8, plant.payload: 0.5, sensors.noise_seed: 2}}
  - {name: noisy-late, set: {sensors.noise_std: 8.7e-4, sensors.delay: 2, plant.supply_pressure: 3.7e5, sensors.noise_seed: 3}}
  - {name: noisier-tuning, set: {sensors.noise_std: 1.3e-3, sensors.delay: 3, sensors.pressure_noise_std: 2000, sensors.noise_seed: 4}}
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
budget: {evaluations: 200}
algorithm: pagmo:cmaes
seed: 21
