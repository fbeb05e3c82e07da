plant:
  initial_q: [0.5, 0.5, 0.5]
