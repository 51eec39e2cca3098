# @package _global_
# Neural vs n-gram only: the Table II sweep (for the best n-gram) and LSTM/Transformer CV.
#   python experiments/reproduce.py experiment=neural_vs_ngram
stages: [table2, neural]
neural:
  overrides:
    d_model: 64
    epochs: 40
    patience: 6
    progress: false
hydra:
  run:
    dir: ${paths.root_dir}/outputs/neural_vs_ngram/${now:%Y-%m-%d_%H-%M-%S}
