controllers:
  lqr: {K: [1, 2]}
