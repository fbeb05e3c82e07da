plant: {type: pam-rig}
fdi:
  chamber_gain: 1.5
