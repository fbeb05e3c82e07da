controller:
  type: eafsmc
  parameter_set: paper-best
