controller:
  type: sofsmc
  W_s: 2
