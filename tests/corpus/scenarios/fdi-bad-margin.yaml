plant: {type: pam-rig}
fdi:
  isolation_margin: -1
