simulation:
  duration: 1.0e12
