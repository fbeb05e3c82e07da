reference:
  type: csv
