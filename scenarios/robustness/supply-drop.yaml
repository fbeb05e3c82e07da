name: rig-supply-drop
description: Supply pressure falls from 4 to 3 bar (gauge) between t = 8 s and 8.5 s and stays there.
plant:
  type: pam-rig
  supply_schedule: {t: [8.0, 8.5], p: [4.0e5, 3.0e5]}
controller:
  type: eafsmc
