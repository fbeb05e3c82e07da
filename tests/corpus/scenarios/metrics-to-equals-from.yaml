metrics:
  from: 4
  to: 4
