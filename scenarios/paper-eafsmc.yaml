# The paper's controller, EAFSMC (eq 22-31, 46; Figures 8-12), on the paper-steps reference.
# Plant, reference, simulation: as scenarios/paper-steps.yaml (omitted keys keep those defaults).
# parameter_set picks the preset; the keys below restate the tuned preset and may be edited.
name: paper-eafsmc
description: EAFSMC (corrected laws E3/E4, projection G1, tuned gains) on the paper's filtered steps
controller:
  type: eafsmc
  parameter_set: tuned          # tuned | paper-corrected | paper-literal (printed law: diverges)
  lambda: [2, 2]
  mf_grid: paper-eq46           # MFs of each s_i in the grid systems F^, B^ (eq 46; or a list)
  mf_single: paper-eq46         # MFs of s_j in the single-input systems h^_j
  chi_f: [20000, 20000]         # paper prints 4.5e3
  chi_b: [[5, 5], [5, 5]]       # paper prints 4.5e3 (diverges in long runs, see docs/paper.md)
  chi_h: [0.02, 0.02]           # as printed
  B0: [[1, 0], [0, 2]]          # B^(s(0)) = diag(1, 2): every rule's initial consequents
  theta_f0: 0
  theta_h0: 0
  adaptation_sign: corrected    # erratum E3 (printed: theta_dot = -chi s xi)
  tau_in_b_law: true            # erratum E4 (printed law drops tau_k)
  projection:                   # gap G1: every rule's B_l kept in {sigma_min I <= sym(B) <= sigma_max I, |skew| <= skew_max}
    enabled: true
    sigma_min: 0.05
    sigma_max: 50
    skew_max: 50
  robust: {K: [0, 0], boundary_layer: [0.1, 0.1]}   # optional extra -K sat(s/Phi) (0 = the paper)
  lyapunov_s_bound: 0.01        # |s| above which an increase of V_j counts as a violation
metrics:
  from: 2
  to: 20
  hf_cutoff: 5
