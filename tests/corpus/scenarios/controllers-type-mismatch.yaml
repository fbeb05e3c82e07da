controllers:
  smc: {type: pid}
