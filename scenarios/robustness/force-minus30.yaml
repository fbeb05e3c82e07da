name: rig-force-minus30
description: The true muscles are 30 % weaker than the nominal model the actuator inverse uses.
plant:
  type: pam-rig
  muscle: {force_scale: 0.7}
controller:
  type: eafsmc
