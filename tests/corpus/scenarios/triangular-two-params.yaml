controller:
  type: eafsmc
  mf_single:
    - {shape: triangular, params: [0, 1]}
