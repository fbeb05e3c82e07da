plant: {type: two-link}
supervisor:
  safe_action: vent
