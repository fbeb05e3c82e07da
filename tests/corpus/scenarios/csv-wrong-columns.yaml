reference:
  type: csv
  file: ../csv/row-wrong-cells.csv
