simulation:
  period: -0.001
