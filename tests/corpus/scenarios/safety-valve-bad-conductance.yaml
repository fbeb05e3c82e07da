plant:
  type: pam-rig
  safety_valve: {sonic_conductance: -1.0e-8}
