# Word-level LSTM pose LM, tied input/output embeddings. Schema and defaults:
# motionlm.lm.neural.config.LSTMConfig (d_model 64, 1 layer, dropout 0.5, lr 0.01, weight decay 0.01
# on matrices, clip 1.0, 20 warm-up steps then cosine decay to lr x 0.1, 100 epochs, batch 16,
# patience 8, val_fraction 0.1 of the training sentences, open_vocab false, resume true, progress
# true, num_threads 1). Chosen on folds 0-1 of the SRILM reference corpus (docs/neural.md); ~5 s per
# fold on 1 core. n_heads and d_ff are unused by the LSTM.
#   checkpoint: a model.pt to load instead of training;  from_run: plan with a run's saved model
defaults:
  - lstm_schema
  - _self_
