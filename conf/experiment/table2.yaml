# @package _global_
# The paper's Table II grid: orders 2..6 x {Good-Turing, Kneser-Ney, Witten-Bell}, 5-fold CV.
#   python experiments/sweep.py -m experiment=table2
defaults:
  - override /model: ngram

sweep_name: table2
cv:
  n_folds: 5

hydra:
  sweeper:
    params:
      model.order: 2,3,4,5,6
      model.smoothing: gt,kn,wb
