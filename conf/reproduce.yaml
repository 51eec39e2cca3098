# experiments/reproduce.py, the project's main job (make reproduce):
#   default synthetic corpus -> Table I -> Table II sweep -> best model -> plans for the paper's
#   three tasks (Table III, Fig. 5) -> LSTM and Transformer CV -> neural-vs-n-gram table ->
#   learning curve -> report.md in the run directory (outputs/reproduce/<time>/).
# Budget: under ten minutes on a 2-core machine.
# Schema and defaults: motionlm.pipeline.schema.ReproduceApp:
#   stages [table1, table2, plans, neural, sampling, planning, learning_curve]; corpus (source default:
#   the 140-motion synthetic corpus); cv (n_folds 5, fold_seed null: motion i in fold i % 5, the SRILM
#   reference rule)
#   table2: orders [2..6] x smoothing [gt, kn, wb] (interpolate / cutoffs: e.g. [false, true] to add
#     variants), value pooled_ppl (the paper's "combined perplexities from all five rounds")
#   plans: tasks [1, 2, 3] (motionlm/paper.py), translation.min_count 1
#   neural: overrides {progress: false, num_threads: 1} on conf/model/lstm.yaml and transformer.yaml
#     (their sizes and epochs, early stopping); mixture true (the EM mixture of the best n-gram and the
#     LSTM); seeds 3 (each model trained with seeds seed..seed+2: mean ± sd); workers 2 (processes).
#     compare/significance.csv: paired bootstrap CI and permutation p for every pair of models
#   sampling: n 1000 sentences per model (fold 0's models) vs fold 0's held-out motions
#   planning: the paper's tasks + n_random 12 random tasks planned with each model, judged by a
#     held-out n-gram (judge heldout_ngram | mixture)
#   learning_curve: sizes [140, 280] (reduced: the budget), n_folds 3, seeds 2, catalogue largest
#     (one vocabulary at every size), no epoch caps; experiment=learning_curve runs 140..7000 motions.
# The best model is saved (model/) so that plan.py model.from_run=<this run> plans with it.
defaults:
  - reproduce_schema
  - _self_
  - paths: default
  - model@models.ngram: ngram
  - optional model@models.lstm: lstm
  - optional model@models.transformer: transformer
  - planner: astar        # conf/planner: astar (exact, fast) | best_first (the paper's Algorithm 1) | beam
  - experiment: null

hydra:
  run:
    dir: ${paths.root_dir}/outputs/reproduce/${now:%Y-%m-%d_%H-%M-%S}
