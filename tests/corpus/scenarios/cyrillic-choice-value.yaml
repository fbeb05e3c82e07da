controller:
  type: ѕmc
