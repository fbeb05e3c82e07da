reference:
  type: csv
  file: ../csv/non-monotonic.csv
