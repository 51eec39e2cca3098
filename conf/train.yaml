# Cross-validated neural pose LM:  python experiments/train.py model=lstm   (or model=transformer)
# Grid (multirun): python experiments/train.py -m model=lstm model.d_model=32,64 model.dropout=0.3,0.5 model.lr=0.003,0.01
defaults:
  - paths: default
  - model: lstm
  - _self_

seed: 0            # initial weights, dropout, batch order and each fold's validation split
corpus: default    # default = motionlm.prepare.default_corpus(corpus_seed) | an SRILM text file (.txt) | a PoseCorpus JSON (.json)
corpus_seed: 0
n_folds: 5
fold_seed: null    # null = SRILM's reference rule (fold k = motions with index % n_folds == k); an int shuffles first
