# A count-based n-gram model estimated as SRILM's ngram-count does (shared/docs/srilm-compat.md).
# Schema and defaults: motionlm.lm.config.NgramConfig (kind ngram, order 5, smoothing wb, interpolate
# false, cutoffs default, cdiscount 0.5, addsmooth 1.0, unk false, arpa null, from_run null).
#   order: 2..6 in the paper's Table II (1..9 allowed; SRILM's own default is 3)
#   smoothing: gt (Good-Turing/Katz) | wb (Witten-Bell) | kn (modified Kneser-Ney) | ukn (original KN)
#              | cdiscount (absolute discounting, constant model.cdiscount) | addsmooth (model.addsmooth)
#   cutoffs: default (SRILM's gtNmin: singleton >=3-grams dropped) | none (every count kept)
#   unk: open vocabulary (<unk>) as ngram-count -unk;  arpa: load this ARPA file instead of estimating
#   from_run: a train / sweep-job / reproduce run directory: plan with the model it saved
defaults:
  - ngram_schema
  - _self_
