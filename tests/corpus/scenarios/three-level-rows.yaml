reference:
  type: steps
  levels:
    - [1, 0]
    - [0, 1]
    - [1, 1]
