simulation:
  substeps: 1
  max_substeps: -3
