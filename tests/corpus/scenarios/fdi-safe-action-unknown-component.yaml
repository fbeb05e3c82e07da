plant: {type: pam-rig}
fdi:
  safe_action: {valves: vent}
