simulation:
  duration: twenty
