name: rig-nominal
description: >
  The paper's filtered step sequence on the PAM rig model (SPEC 1 and 7): two antagonistic
  MAS-10 pairs on 20 mm pulleys, MPYE proportional valves at 4 bar, hysteresis, friction,
  gravity, 14400-count encoders, 12-bit D/A, pressure sensors for the actuator inverse.
plant:
  type: pam-rig
controller:
  type: smc
