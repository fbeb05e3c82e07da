controller:
  type: fsmc
  mfs: 4
