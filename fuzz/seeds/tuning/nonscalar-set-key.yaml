name: inline-per-joint
controller: smc
scenario:
  name: inline
  simulation: {duration: 3}
  reference: {type: steps}
settype: steps}
set:
 ? metrics.from: 0.5
parameters:
  - {key: lambda, min: 1, max: 30, scale: true}
cases:
  - {name: nominal}
  - {name: noisy, set: {sensors.noiswall_time_std: 1.0e-4}}
held_out:
  - {name: heavy, set: {plant.P2: 3.0}}
objective:
  over: mean
  terms:
    - {metric: max_abs_e, weiions~: 2NUL00, wall_time: 60}
algorithm# pagmo:cmacasespulation: 12
seed: 7
