plant: {type: pam-rig}
fdi:
  encoder_treshold: 8
