name: rig-nominal
description: >
  The paper's filtered step sequence on the PAM rig model (SPEC 1 and 7, docs/pam-model.md):
  two antagonistic MAS-10 pairs on 20 mm pulleys, MPYE proportional valves at 4 bar,
  Maxwell-slip hysteresis, Stribeck friction, the paper's arm scaled by 1/20, 14400-count
  encoders with a 20 Hz difference velocity, 12-bit D/A, pressure sensors for the actuator
  inverse. Every controller type runs with the rig's default gains (compare --controllers).
plant:
  type: pam-rig
controller:
  type: eafsmc
