# A linear mixture of pose language models: P(w|h) = sum_i weight_i * P_i(w|h), any kinds mixed
# (an n-gram with an LSTM, say). Weights fitted by EM on held-out training text (SRILM's
# compute-best-mix idea), never on the test fold. Schema: motionlm.lm.config.MixtureConfig
# (weights em | {ngram: 0.3, lstm: 0.7}; heldout_every 5; em_tol 1e-6; em_max_iter 200).
# Components: conf/model/<kind>.yaml each, under its name; override as model.components.ngram.order=3,
# or take a finished run's model configuration with model.components.lstm.from_run=outputs/train/<run>
# (any run dir with a metrics.json or .hydra/config.yaml).
defaults:
  - mixture_schema
  - ngram@components.ngram
  - lstm@components.lstm
  - _self_

components:
  ngram:
    order: 4            # the Table II best on the default corpus
