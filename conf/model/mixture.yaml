# A linear mixture of pose language models: P(w|h) = sum_i weight_i * P_i(w|h), any kinds mixed
# (an n-gram with an LSTM, say). Weights fitted by EM on held-out training text (SRILM's
# compute-best-mix idea), never on the test fold. Components: conf/model/<kind>.yaml each, under
# its name; override as model.components.ngram.order=3, or take a finished run's model
# configuration with model.components.lstm.from_run=outputs/train/<run> (any run dir with a
# metrics.json or .hydra/config.yaml).
defaults:
  - ngram@components.ngram
  - lstm@components.lstm
  - _self_

kind: mixture
components:
  ngram:
    order: 4            # the Table II best on the default corpus
weights: em             # em | {ngram: 0.3, lstm: 0.7} (fixed weights summing to 1)
heldout_every: 5        # EM held-out text: every k-th training sentence (components refit without it)
em_tol: 1.0e-06         # EM stops when the mean log10 likelihood per token changes less than this
em_max_iter: 200
