"""Small stand-ins for the model engines, used by the experiments tests (holds no tests).

``fake_fit`` has the signature of ``motionlm.lm.factory.fit_scorer``: an add-k bigram model over
the training vocabulary, whose perplexity falls with ``order`` (k = 1/order) so tables have a
clear best cell; modified Kneser-Ney at order >= 4 fails as SRILM does on sparse counts.
"""

from __future__ import annotations

import numpy as np

from motionlm.errors import EstimationError
from motionlm.lm.scoring import Vocabulary

KN_FAILURE = "one of modified KneserNey discounts is negative (count-of-count n2 of order 4 is zero)"


class AddKBigram:
    def __init__(self, train, k):
        self.vocab = Vocabulary.build({w for s in train for w in s})
        V = len(self.vocab)
        counts = np.zeros((V, V))
        for s in train:
            ids = [self.vocab.bos_id] + [self.vocab.id(w) for w in s] + [self.vocab.eos_id]
            for a, b in zip(ids, ids[1:]):
                counts[a, b] += 1
        counts += k
        counts[:, self.vocab.bos_id] = 0.0
        counts[:, self.vocab.unk_id] = 0.0
        with np.errstate(divide="ignore"):
            self.table = np.log10(counts / counts.sum(axis=1, keepdims=True))

    def initial_state(self):
        return self.vocab.bos_id

    def logprobs(self, states):
        return self.table[list(states)]

    def advance(self, state, token):
        return int(token)


def fake_fit(cfg, train, *, seed=0, run_dir=None, val=None):
    if cfg.get("smoothing") == "kn" and int(cfg.get("order", 3)) >= 4:
        raise EstimationError(KN_FAILURE)
    return AddKBigram(train, 1.0 / int(cfg.get("order", 3)))
