# A campaign with the Python example law (examples/python-law/README.md): PD + gravity
# compensation against the built-in PID on the vertical two-link arm, the true link inertias off
# by up to 20 % (the law's estimates stay at the nominal values), 4 samples each.
name: pd-gravity-vertical
description: >
  pd-gravity (a Python law) and pid on a 6 s paper-steps run in the vertical plane, P1 and P2
  drawn within 20 % of nominal, white angle noise.
base: paper-steps
controllers: [pd-gravity, pid]
samples: 4
seed: 36
tolerance: 0.1
set:
  plant.gravity: true
  simulation.duration: 6
  metrics.from: 1
parameters:
  - path: plant.P1
    uniform: [0.8, 1.2]
  - path: plant.P2
    uniform: [1.6, 2.4]
  - path: sensors.noise_std
    uniform: [0, 1.0e-4]
