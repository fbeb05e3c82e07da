simulation:
  noise_std: 0.01
