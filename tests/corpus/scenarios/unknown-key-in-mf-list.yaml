controller:
  type: eafsmc
  mf_grid:
    - {shape: gaussian, params: [0, 1], colour: red}
