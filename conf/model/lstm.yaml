# Word-level LSTM pose LM (motionlm.lm.neural.NeuralConfig). Tied input/output embeddings.
# Defaults chosen on folds 0-1 of the SRILM reference corpus (docs/neural.md); ~5 s per fold on 1 core.
kind: lstm
d_model: 64          # embedding = hidden size (tied)
n_layers: 1
n_heads: 4           # unused by the LSTM
d_ff: 128            # unused by the LSTM
dropout: 0.5         # embeddings and LSTM output
lr: 0.01             # peak AdamW learning rate
weight_decay: 0.01   # matrices only
clip_grad_norm: 1.0
warmup_steps: 20     # linear warm-up, then cosine decay to lr * min_lr_ratio at the last epoch
min_lr_ratio: 0.1
epochs: 100
batch_size: 16       # sentences (motions) per step
patience: 8          # early stopping: epochs without validation improvement
val_fraction: 0.1    # validation split carved from the TRAINING sentences of each fold
open_vocab: false    # false: <unk> has P = 0, unseen test tokens are OOVs (as SRILM without -unk)
checkpoint: null     # a model.pt to load instead of training
resume: true         # continue from run_dir/last.pt of the same run
progress: true       # tqdm bar
num_threads: 1       # torch threads while training (0 = leave torch's default); 1 is fastest for these sizes
