controller:
  type: fsmc
  mfs: 17
