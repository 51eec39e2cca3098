"""(No tests here.) Hand-made corpora and count-based Scorers for the planning and experiments tests
(no n-gram engine needed)."""

from __future__ import annotations

import math

import numpy as np

from motionlm.corpus import PoseCorpus, PoseSentence
from motionlm.lm.scoring import BOS, EOS, Vocabulary

# token -> [(next, probability, mean translation m)]
CHAIN = {
    "LFRF_1": [("LF_1", 0.5, 0.07), ("RF_1", 0.5, 0.07)],
    "LF_1": [("LFRF_2", 0.8, 0.25), ("LFRF_1", 0.2, 0.2)],
    "RF_1": [("LFRF_3", 0.8, 0.25), ("LFRF_1", 0.2, 0.2)],
    "LFRF_2": [("RF_1", 0.7, 0.3), ("LFRFRH_1", 0.3, 0.05)],
    "LFRF_3": [("LF_1", 0.7, 0.3), ("LFRFLH_1", 0.3, 0.05)],
    "LFRFRH_1": [("LFRH_1", 0.6, 0.1), ("RFRH_1", 0.4, 0.1)],
    "LFRH_1": [("LFRFRH_1", 0.5, 0.4), ("LF_1", 0.5, 0.35)],
    "RFRH_1": [("LFRFRH_1", 0.6, 0.4), ("RF_1", 0.4, 0.35)],
    "LFRFLH_1": [("LFLH_1", 0.5, 0.1), ("RFLH_1", 0.5, 0.1)],
    "LFLH_1": [("LFRFLH_1", 0.5, 0.4), ("LF_1", 0.5, 0.35)],
    "RFLH_1": [("LFRFLH_1", 0.5, 0.4), ("RF_1", 0.5, 0.35)],
}


def walk_corpus(n_motions: int = 60, seed: int = 0, target_m: tuple[float, float] = (2.0, 6.0)) -> PoseCorpus:
    """Random walks on CHAIN from LFRF_1 back to LFRF_1, CoM along x, translations with 5% noise."""
    rng = np.random.default_rng(seed)
    sents = []
    for _ in range(n_motions):
        target = rng.uniform(*target_m)
        toks, xs = ["LFRF_1"], [0.0]
        while True:
            opts = CHAIN[toks[-1]]
            k = rng.choice(len(opts), p=[o[1] for o in opts])
            nxt, _, t = opts[k]
            if nxt == "LFRF_1" and xs[-1] < target and len(toks) < 200:
                continue
            toks.append(nxt)
            xs.append(xs[-1] + t * (1 + 0.05 * rng.standard_normal()))
            if nxt == "LFRF_1" or len(toks) >= 200:
                break
        com = np.column_stack([xs, np.zeros(len(xs)), np.full(len(xs), 1.0)])
        n = len(toks)
        sents.append(PoseSentence(tokens=tuple(toks), com_world_m=com, start_s=np.arange(n, dtype=float),
                                  end_s=np.arange(n, dtype=float) + 1, meta={"subject_height_m": 1.80}))
    return PoseCorpus(sents)


class BigramScorer:
    """add-k bigram model: state = the last token id; every word finite (k > 0)."""

    def __init__(self, sentences, k: float = 0.01, extra_tokens=()) -> None:
        words = {w for s in sentences for w in s} | set(extra_tokens)
        self.vocab = Vocabulary.build(words)
        V = len(self.vocab)
        counts = np.zeros((V, V))
        for s in sentences:
            ids = [self.vocab.bos_id] + [self.vocab.id(w) for w in s] + [self.vocab.eos_id]
            for a, b in zip(ids, ids[1:]):
                counts[a, b] += 1
        counts += k
        counts[:, self.vocab.bos_id] = 0.0
        counts[:, self.vocab.unk_id] = 0.0
        with np.errstate(divide="ignore"):
            self.table = np.log10(counts / counts.sum(axis=1, keepdims=True))
        self.calls = 0

    def initial_state(self):
        return self.vocab.bos_id

    def logprobs(self, states):
        self.calls += 1
        return self.table[list(states)]

    def advance(self, state, token):
        return int(token)


class TrigramScorer(BigramScorer):
    """add-k trigram over the pair (previous, last): a model with more states than tokens."""

    def __init__(self, sentences, k: float = 0.01) -> None:
        super().__init__(sentences, k)
        V = len(self.vocab)
        tri = np.zeros((V, V, V))
        for s in sentences:
            ids = [self.vocab.bos_id, self.vocab.bos_id] + [self.vocab.id(w) for w in s] + [self.vocab.eos_id]
            for a, b, c in zip(ids, ids[1:], ids[2:]):
                tri[a, b, c] += 1
        big = 10.0 ** self.table
        tri = tri + k * 50 * big[None, :, :]
        tri[..., self.vocab.bos_id] = 0.0
        with np.errstate(divide="ignore", invalid="ignore"):
            self.tri = np.log10(tri / tri.sum(axis=2, keepdims=True))
        self.tri[~np.isfinite(self.tri)] = -math.inf

    def initial_state(self):
        return (self.vocab.bos_id, self.vocab.bos_id)

    def logprobs(self, states):
        self.calls += 1
        return np.stack([self.tri[a, b] for a, b in states])

    def advance(self, state, token):
        return (state[1], int(token))


def sentences_of(corpus: PoseCorpus) -> list[list[str]]:
    return corpus.token_lists()


_ = (BOS, EOS)
