reference:
  levels:
    - [1, 0]
    - []
