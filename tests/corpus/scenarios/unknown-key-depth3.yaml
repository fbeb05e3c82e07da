controller:
  type: smc
  estimate:
    P1: 1.5
    P3: 2
