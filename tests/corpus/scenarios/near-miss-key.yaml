simulation:
  duraton: 5
