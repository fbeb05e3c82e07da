simulation:
  integrator: dopri5
  abs_tol: 1.0e-300
