name: ellipse-shared
controller: sta
base: paper-ellipse
parameters:
  - {key: lambda, min: 2, max: 12}
  - {key: k2, min: 0.1, max: 50, scale: log}
cases: [{name: a, set: {simulation.duration: 5}}]
objective: {terms: [{metric: rmse}]}
budget: {evaluations: 5}
algorithm: pagmo:pso
