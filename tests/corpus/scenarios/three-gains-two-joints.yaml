controller:
  type: smc
  K: [45, 21, 10]
