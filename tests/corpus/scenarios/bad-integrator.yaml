simulation:
  integrator: euler
