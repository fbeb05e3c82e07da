simulation:
  duration: -20
