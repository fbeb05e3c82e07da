metrics:
  from: 5
  to: 3
