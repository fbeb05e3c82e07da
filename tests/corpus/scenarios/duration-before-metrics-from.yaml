name: short
simulation:
  duration: 1
