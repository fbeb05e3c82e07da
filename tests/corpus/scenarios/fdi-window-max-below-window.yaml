plant: {type: pam-rig}
fdi:
  isolation_window: 0.02
  isolation_window_max: 0.01
