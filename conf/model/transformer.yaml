# Causal Transformer pose LM (pre-LN GPT blocks, sinusoidal positions, tied embeddings). Schema and
# defaults: motionlm.lm.neural.config.TransformerConfig (the LSTM's, but dropout 0.2 on embeddings,
# attention and residual branches, lr 0.003, 80 epochs; 1 block of 4 heads, d_ff 128). ~4 s per fold
# on 1 core (docs/neural.md).
defaults:
  - transformer_schema
  - _self_
