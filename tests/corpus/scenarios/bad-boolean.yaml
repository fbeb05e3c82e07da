plant:
  gravity: maybe
