# Causal Transformer pose LM (pre-LN GPT blocks, sinusoidal positions, tied embeddings).
# Defaults chosen on folds 0-1 of the SRILM reference corpus (docs/neural.md); ~4 s per fold on 1 core.
kind: transformer
d_model: 64
n_layers: 1          # blocks
n_heads: 4
d_ff: 128
dropout: 0.2         # embeddings, attention weights, residual branches
lr: 0.003
weight_decay: 0.01
clip_grad_norm: 1.0
warmup_steps: 20
min_lr_ratio: 0.1
epochs: 80
batch_size: 16
patience: 8
val_fraction: 0.1
open_vocab: false
checkpoint: null
resume: true
progress: true
num_threads: 1
