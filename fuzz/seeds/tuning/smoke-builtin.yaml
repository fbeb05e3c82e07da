# scenarios/tuning/smoke.yaml with the built-in base (no file to resolve).
name: tune-smoke
description: >
  The super-twisting controller's surface slope and twisting gains on a 4 s paper-steps run and
  one with a heavier second link.
controller: sta
base: paper-steps
parameters:
  - {key: lambda, min: 0.5, max: 20, scale: log}
  - {key: k1, min: 1, max: 100, scale: log}
cases:
  - {name: nominal, set: {simulation.duration: 4}}
  - {name: heavy, set: {simulation.duration: 4, plant.P2: 3.6}}
held_out:
  - {name: light, set: {simulation.duration: 4, plant.P2: 2.4}}
objective:
  over: worst
  terms:
    - {metric: rmse, weight: 1}
    - {metric: tv, weight: 1.0e-6}
constraints: {no_abort: true, no_safe_state: true}
budget: {evaluations: 30}
algorithm: nlopt:LN_BOBYQA
seed: 1
