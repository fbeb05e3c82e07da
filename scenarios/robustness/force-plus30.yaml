name: rig-force-plus30
description: The true muscles are 30 % stronger than the nominal model the actuator inverse uses.
plant:
  type: pam-rig
  muscle: {force_scale: 1.3}
controller:
  type: eafsmc
