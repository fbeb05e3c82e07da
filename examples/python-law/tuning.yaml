# Tuning the Python example law's gains (examples/python-law/README.md): kp and kd (one value
# for both joints each) of pd-gravity on a 6 s run of the vertical two-link arm whose link 2 is
# 20 % heavier than the law's estimate, 24 evaluations of pamctl's CMA-ES. Summed per-joint RMSE
# plus 1e-6 x the torques' total variation [N m]; held out: link 1 20 % lighter.
name: tune-pd-gravity
description: >
  pd-gravity's kp and kd on the vertical paper arm with a 20 % model error (issue 36's example).
controller: pd-gravity
base: paper-steps
parameters:
  - {key: kp, min: 50, max: 5000, scale: log}
  - {key: kd, min: 5, max: 500, scale: log}
cases:
  - {name: heavy-P2, set: {plant.gravity: true, plant.P2: 2.4, simulation.duration: 6, metrics.from: 1}}
held_out:
  - {name: light-P1, set: {plant.gravity: true, plant.P1: 0.8, simulation.duration: 6, metrics.from: 1}}
objective:
  over: worst
  terms:
    - {metric: rmse, weight: 1}
    - {metric: tv, weight: 1.0e-6}
constraints: {no_abort: true, no_safe_state: true}
budget: {evaluations: 24}
algorithm: cmaes
seed: 36
