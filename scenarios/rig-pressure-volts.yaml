name: rig-pressure-volts
description: >
  The paper's configuration (encoders only, no pressure sensors, each controller's output sent
  as volts: PamDrive volts, u = 5 + volt_gain * y, 4 bar) on proportional pressure regulators
  instead of flow valves (issue 18, item 3; docs/pam-model.md "Valve types"): volts set the two
  muscle pressures (their difference ~ 81 kPa per volt around 5 V) through a 20 ms lag, so the
  controller's output acts as a lagged torque rather than a pressure rate. `compare` runs every
  type listed under controllers in volts.
plant:
  type: pam-rig
  valve:
    type: pressure
sensors:
  pressure: false
controller:
  type: eafsmc
  drive: volts
controllers:
  smc: {drive: volts}
  pid: {drive: volts}
  asofsmc: {drive: volts}
  fcmac-smc: {drive: volts}
  sta: {drive: volts}
  eafsmc: {drive: volts}
