# experiments/reproduce.py, the project's main job (make reproduce):
#   default synthetic corpus -> Table I -> Table II sweep -> best model -> plans for the paper's
#   three tasks (Table III, Fig. 5) -> LSTM and Transformer CV -> neural-vs-n-gram table ->
#   learning curve -> report.md in the run directory (outputs/reproduce/<time>/).
# Budget: under ten minutes on a 2-core machine; the neural settings below are kept small for that.
defaults:
  - _self_
  - paths: default
  - model@models.ngram: ngram
  - optional model@models.lstm: lstm
  - optional model@models.transformer: transformer
  - planner: astar        # conf/planner: astar (exact, fast) | best_first (the paper's Algorithm 1) | beam
  - experiment: null

seed: 0
stages: [table1, table2, plans, neural, learning_curve]
corpus:
  source: default        # the default 140-motion synthetic corpus (motionlm.prepare.default_corpus)
  path: null
  seed: ${seed}
  n_motions: null
cv:
  n_folds: 5             # the paper's 5-fold cross-validation
  fold_seed: null        # motion i in fold i % 5 (the SRILM reference rule)
tensorboard: true

table2:                  # the paper's grid
  orders: [2, 3, 4, 5, 6]
  smoothing: [gt, kn, wb]
  interpolate: null      # e.g. [false, true] to add interpolated variants
  cutoffs: null          # e.g. [default, none]
  value: pooled_ppl      # the paper's "combined perplexities from all five rounds"

plans:
  tasks: [1, 2, 3]       # the paper's three tasks (motionlm.planning.task.paper_task)
  translation:           # motionlm.planning.translation.TranslationModel settings
    min_count: 1

neural:
  overrides:             # applied to conf/model/lstm.yaml and transformer.yaml in this job only:
    progress: false      # the default sizes and epochs (100 / 80, early stopping) train in seconds per fold
    num_threads: 1
  mixture: true          # also the EM mixture of the best n-gram and the LSTM (conf/model/mixture.yaml's method)

learning_curve:
  sizes: [140, 700, 1400, 7000]
  # fewer folds on the large corpora (time budget); the 140-motion point reuses the Table II and
  # neural jobs above (same corpus, folds and settings). Avoid 2 folds: the generator alternates
  # walking directions, so the unshuffled rule i % 2 puts one direction in the test fold
  # (7000 motions, 3-gram wb: 4.59 with 1625 OOVs at 2 folds vs 2.67 at 5 folds)
  n_folds: {140: 5, 700: 3, 1400: 3, 7000: 3}
  neural_overrides:      # per size and model: caps on training (more data per epoch, fewer epochs)
    700: {lstm: {epochs: 40}, transformer: {epochs: 40}}
    1400: {lstm: {epochs: 24}, transformer: {epochs: 24}}
    7000: {lstm: {epochs: 8, batch_size: 64}, transformer: {epochs: 8, batch_size: 64}}

hydra:
  run:
    dir: outputs/reproduce/${now:%Y-%m-%d_%H-%M-%S}
  job:
    chdir: false
