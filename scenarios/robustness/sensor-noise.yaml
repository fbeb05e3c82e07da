name: rig-sensor-noise
description: >
  White noise on the joint angles (sigma = 1e-3 rad, about 2.3 encoder counts, before the
  encoder) and on the pressure sensors (sigma = 2 kPa), seeded.
plant:
  type: pam-rig
sensors: {noise_std: 1.0e-3, pressure_noise_std: 2000, noise_seed: 7}
controller:
  type: eafsmc
