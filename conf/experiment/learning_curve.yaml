# @package _global_
# The learning curve alone: corpora of 140, 700, 1400 and 7000 generated motions, the best n-gram
# (from a Table II sweep on the 140-motion corpus) and both neural models at each size.
#   python experiments/reproduce.py experiment=learning_curve
stages: [table2, learning_curve]
learning_curve:
  sizes: [140, 700, 1400, 7000]
  n_folds: {140: 5, 700: 5, 1400: 5, 7000: 3}
  neural_overrides: {}
neural:
  overrides:
    d_model: 64
    epochs: 30
    patience: 5
    progress: false
hydra:
  run:
    dir: ${paths.root_dir}/outputs/learning_curve/${now:%Y-%m-%d_%H-%M-%S}
