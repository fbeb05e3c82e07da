simulation:
  duration: 1.0e7
  period: 1.0e-6
