name: inline-per-joint
controller: smc
scenario:
  name: inline
  simulation: {duration: 3}
  reference: {type: steps}
set:
  metrics.from: 0.5
parameters:
  - {key: lambda, min: 1, max: 30, scale: log, per_joint: true}
cases:
  - {name: nominal}
  - {name: noisy, set: {sensors.noise_std: 1.0e-4}}
held_out:
  - {name: heavy, set: {plant.P2: 3.0}}
objective:
  over: mean
  terms:
    - {metric: max_abs_e, weight: 2, after: 1.5, joint_weights: [1, 0.5]}
    - {metric: iae}
    - {metric: energy, weight: 1.0e-9}
constraints: {no_abort: true, no_safe_state: false, max_saturated_share: 0.2}
budget: {evaluations: 200, wall_time: 60}
algorithm: pagmo:cmaes
population: 12
seed: 7
