name: truncated
controller:
  type: smc
  K: [45, 2