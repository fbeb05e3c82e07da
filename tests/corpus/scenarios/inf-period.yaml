simulation:
  period: .inf
