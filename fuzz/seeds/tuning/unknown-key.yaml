# near-valid: 'lamda' is not a parameter of sta
name: bad-key
controller: sta
base: paper-steps
parameters:
  - {key: lamda, min: 0.5, max: 20, scale: log}
cases: [{name: nominal}]
objective: {terms: [{metric: rmse}]}
