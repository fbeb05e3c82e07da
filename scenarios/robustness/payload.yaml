name: rig-payload
description: Nominal rig with a +50 % tip mass (0.8 kg on m2 = 1.6 kg); the controllers keep the nominal estimates.
plant:
  type: pam-rig
  payload: 0.8
controller:
  type: eafsmc
