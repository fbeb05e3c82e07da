plant: {type: pam-rig}
fdi:
  safe_action: {valve: dump}
