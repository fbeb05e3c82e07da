# A parameter sweep on the paper's study: the EAFSMC (the paper's tuned set, scenarios/paper-eafsmc.yaml)
# on paper-steps over a grid of the surface slope lambda and the adaptation gain chi_f
# (5 x 3 = 15 runs, no random draws). The paper chose these by trial and error.
#   pamctl campaign scenarios/campaigns/paper-steps-sweep.yaml -o results/paper-steps-sweep
name: paper-steps-sweep
description: >
  EAFSMC on paper-steps: surface slope lambda (both joints) x adaptation gain chi_f (both joints).
base: ../paper-eafsmc.yaml
controllers: [eafsmc]
samples: 1
noise_seed: base
tolerance: 0.05
parameters:
  - path: controller.lambda
    grid: [[1, 1], [2, 2], [3, 3], [4, 4], [6, 6]]
  - path: controller.chi_f
    grid: [[5000, 5000], [20000, 20000], [80000, 80000]]
