reference:
  type: square-wave
