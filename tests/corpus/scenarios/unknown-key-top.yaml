name: x
simulaton:
  duration: 5
