name: rig-disturbance
description: External torque pulses of 1 N m for 0.2 s on joint 1 at t = 12 s and -0.5 N m on joint 2 at t = 17 s.
plant:
  type: pam-rig
  disturbances:
    - {joint: 1, start: 12.0, duration: 0.2, torque: 1.0}
    - {joint: 2, start: 17.0, duration: 0.2, torque: -0.5}
controller:
  type: eafsmc
