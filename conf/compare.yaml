# experiments/compare.py: scan run directories (sweeps and neural runs) into the Table II layout.
#   python experiments/compare.py                          (everything under outputs/sweep)
#   python experiments/compare.py 'runs=[outputs/sweep/table2,outputs/train]'
# Schema and defaults: motionlm.pipeline.schema.CompareApp: runs [outputs/sweep] (relative to the
# project root), value pooled_ppl (the paper's combined perplexity) | mean_ppl, corpus_sha256 null
# (a prefix restricts Table II to one corpus), paper true (the paper's values beside ours), figure
# true (table2_heatmap.png). metrics.json names the best job's run directory: plan with it by
#   python experiments/plan.py model.from_run=<best.run_dir>
defaults:
  - compare_schema
  - _self_
  - paths: default

hydra:
  run:
    dir: ${paths.root_dir}/outputs/compare/${now:%Y-%m-%d_%H-%M-%S}
