simulation:
  substeps: 2.5
