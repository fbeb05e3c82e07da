metrics:
  from: 30
