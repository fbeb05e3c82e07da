controller:
  type: smc
  K: [.nan, 21]
