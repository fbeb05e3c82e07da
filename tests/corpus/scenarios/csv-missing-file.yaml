reference:
  type: csv
  file: no-such-reference.csv
