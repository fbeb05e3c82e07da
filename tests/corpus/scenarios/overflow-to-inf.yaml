plant:
  P1: 1e400
