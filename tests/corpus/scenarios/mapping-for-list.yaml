controller:
  lambda: {joint1: 2, joint2: 2}
