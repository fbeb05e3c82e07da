simulation:
  duration: .nan
