simulation:
  period: 0
