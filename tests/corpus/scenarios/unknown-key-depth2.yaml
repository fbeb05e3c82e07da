plant:
  P1: 1
  mass: 3
