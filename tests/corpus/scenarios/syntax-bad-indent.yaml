plant:
  P1: 1
    P2: 2
