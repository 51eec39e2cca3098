# experiments/compare.py: scan run directories (sweeps and neural runs) into the Table II layout.
#   python experiments/compare.py                          (everything under outputs/sweep)
#   python experiments/compare.py 'runs=[outputs/sweep/table2,outputs/train]'
defaults:
  - _self_
  - paths: default

seed: 0
runs: [outputs/sweep]   # folders (or metrics.json files) to scan, relative to the project root
value: pooled_ppl       # pooled_ppl (the paper's combined perplexity) | mean_ppl (mean over folds)
corpus_sha256: null     # restrict Table II to one corpus (prefix of its fingerprint)
paper: true             # show the paper's Table II values beside ours
figure: true            # write table2_heatmap.png

hydra:
  run:
    dir: outputs/compare/${now:%Y-%m-%d_%H-%M-%S}
