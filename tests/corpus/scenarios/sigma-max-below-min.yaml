controller:
  type: eafsmc
  projection: {enabled: true, sigma_min: 2, sigma_max: 1}
