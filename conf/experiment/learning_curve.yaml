# @package _global_
# The full learning curve: corpora of 140, 700, 1400 and 7000 generated motions, tokenised by one
# catalogue fitted on the largest; the best n-gram (from a Table II sweep on the 140-motion corpus)
# and both neural models at each size, trained to early-stopping convergence (no epoch cap) with 3
# seeds each. Hours on 2 CPU cores (the 7000-motion corpus alone takes minutes to generate).
#   python experiments/reproduce.py experiment=learning_curve
stages: [table2, learning_curve]
learning_curve:
  sizes: [140, 700, 1400, 7000]
  n_folds: {140: 5, 700: 5, 1400: 5, 7000: 3}
  neural_overrides: {}
  seeds: 3
hydra:
  run:
    dir: ${paths.root_dir}/outputs/learning_curve/${now:%Y-%m-%d_%H-%M-%S}
