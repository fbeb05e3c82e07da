# EAFSMC exactly as printed (eq 31 sign, no tau_k in the B law, no projection, printed gains).
# It diverges: pamctl reports the divergence, exits non-zero and writes no result.
name: paper-eafsmc-literal
description: EAFSMC with the printed adaptation laws and gains (expected to diverge)
controller:
  type: eafsmc
  parameter_set: paper-literal
