# EAFSMC with the printed gains (chi_f = chi_b = 4.5e3, chi_h = 0.02) and the corrected laws.
name: paper-eafsmc-corrected
description: EAFSMC, printed gains, corrected adaptation laws (E3, E4) and projection (G1)
controller:
  type: eafsmc
  parameter_set: paper-corrected
