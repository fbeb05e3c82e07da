simulation:
  integrator: dopri5
  rel_tol: 1.0e-300
