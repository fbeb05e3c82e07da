name: paper-eafsmc
description: >
  The EAFSMC's surface slope and F-adaptation rate on the paper's filtered steps (issue 20): the
  tuned set came from a 5 x 3 hand grid (docs/paper.md); here CMA-ES (120 evaluations, the tuned
  set in its first generation) minimises the worst of three 20 s runs (the paper's arm, P1 20 %
  lighter, P2 20 % heavier than the controller's estimate) of the summed RMSE, the summed max |e|
  after 5 s and 1e-6 x the torques' total variation [N m]. Held out: the opposite mismatches, a 60 s
  run (long-run stability of the adaptation) and 0.1 mrad of angle noise.
controller: eafsmc
base: ../paper-steps.yaml
parameters:
  - {key: lambda, min: 0.5, max: 10, scale: log}
  - {key: chi_f, min: 1000, max: 200000, scale: log}
cases:
  - {name: nominal}
  - {name: light-P1, set: {plant.P1: 0.8}}
  - {name: heavy-P2, set: {plant.P2: 2.4}}
held_out:
  - {name: heavy-P1, set: {plant.P1: 1.2}}
  - {name: light-P2, set: {plant.P2: 1.6}}
  - {name: long, set: {simulation.duration: 60, metrics.to: 60}}
  - {name: noisy, set: {sensors.noise_std: 1.0e-4, sensors.noise_seed: 3}}
objective:
  over: worst
  terms:
    - {metric: rmse, weight: 1}
    - {metric: max_abs_e, after: 5, weight: 1}
    - {metric: tv, weight: 1.0e-6}
constraints: {no_abort: true, no_safe_state: true}
budget: {evaluations: 120}
algorithm: pagmo:cmaes
seed: 20
