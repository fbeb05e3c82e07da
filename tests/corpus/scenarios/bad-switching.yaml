controller:
  type: smc
  switching: bang
