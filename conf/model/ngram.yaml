# A count-based n-gram model estimated as SRILM's ngram-count does (shared/docs/srilm-compat.md).
kind: ngram
order: 5          # 2..6 in the paper's Table II; SRILM's default is 3
smoothing: wb     # gt (Good-Turing/Katz) | wb (Witten-Bell) | kn (modified Kneser-Ney) | ukn (original KN)
                  # | cdiscount (absolute discounting) | addsmooth (additive smoothing)
interpolate: false
cutoffs: default  # default = SRILM's gtNmin (singleton >=3-grams dropped) | none = every count kept
cdiscount: 0.5    # with smoothing=cdiscount: the constant D in [0, 1] subtracted from every count (-cdiscount D)
addsmooth: 1.0    # with smoothing=addsmooth: the delta added to every count (-addsmooth D; 1 = Laplace)
unk: false        # open vocabulary (<unk>) as ngram-count -unk
arpa: null        # load this ARPA file instead of estimating
