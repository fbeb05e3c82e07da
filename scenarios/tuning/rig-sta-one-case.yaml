name: tune-rig-sta-one-case
description: >
  The tuning that measures how a one-case tuning uses the cores (issue 35, docs/tuning.md,
  "Parallel"): sta's four gains (one value for both joints each, so n = 4 and CMA-ES's default
  generation is 8 points) on one 20 s step run of the PAM rig model, 80 evaluations of pamctl's
  CMA-ES (10 generations). Summed per-joint RMSE plus 1e-7 x the valve commands' total
  variation [V]; held out: muscles 20 % weaker with a 0.5 kg payload.
controller: sta
base: ../robustness/nominal.yaml
parameters:
  - {key: lambda, min: 2, max: 80, scale: log}
  - {key: A, min: 0.05, max: 5, scale: log}
  - {key: k1, min: 0.02, max: 5, scale: log}
  - {key: k2, min: 0.2, max: 50, scale: log}
cases:
  - {name: nominal, set: {sensors.noise_seed: 1}}
held_out:
  - {name: weak-heavy, set: {plant.muscle.force_scale: 0.8, plant.payload: 0.5, sensors.noise_seed: 2}}
objective:
  over: worst
  terms:
    - {metric: rmse, weight: 1}
    - {metric: tv, weight: 1.0e-7}
constraints: {no_abort: true, no_safe_state: true}
budget: {evaluations: 80}
algorithm: cmaes
seed: 35
