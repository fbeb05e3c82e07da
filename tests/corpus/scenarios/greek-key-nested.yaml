simulation:
  duratiοn: 5
