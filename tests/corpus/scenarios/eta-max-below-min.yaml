controller:
  type: asofsmc
  eta_min: 5
  eta_max: 1
