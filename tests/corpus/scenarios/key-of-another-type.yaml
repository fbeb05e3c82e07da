controller:
  type: smc
  chi_f: [1, 2]
