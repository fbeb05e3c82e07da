# near-valid: log scale from a non-positive min, a bound the controller refuses, a case twice
name: bad-bounds
controller: sta
base: paper-steps
parameters:
  - {key: lambda, min: 0, max: 20, scale: log}
  - {key: k1, min: -5, max: 10}
cases:
  - {name: nominal, set: {controller.lambda: 3}}
  - {name: nominal, set: {plant.P2: 3.6}}
objective: {over: best, terms: []}
budget: {evaluations: 0}
algorithm: nlopt:LN_NEWUOA
