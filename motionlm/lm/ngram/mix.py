"""Mixing back-off n-gram models as SRILM 1.7.3's ``ngram -mix-lm`` does.

Two ways, as in SRILM:

- :func:`merge_static` -- ``ngram -lm A -mix-lm B -lambda L [-mix-lm2 C -mix-lambda2 L2 ...]``
  without ``-bayes``: ONE back-off model (what ``-ppl`` scores and ``-write-lm`` writes). Its
  n-grams are the union of the components' explicit n-grams; each gets the interpolated
  probability ``sum_i w_i P_i(w | h)``, every ``P_i`` by component i's own back-off lookup; the
  context nodes are the main model's plus the contexts of the new n-grams; then every backoff
  weight is recomputed (SRILM's recomputeBOWs) and unigram mass left over is distributed
  (distributeProb). Arithmetic as SRILM's: probabilities in double, each stored log10 value a
  float32. Several components are merged one after the other, as ngram.cc does: the running
  merge M (weight s = w_0 + ... + w_{i-1}) with component i: ``(s / (s + w_i)) M + (w_i / (s + w_i)) C_i``.
- :func:`dynamic_mixture` -- the same command with ``-bayes 0``: SRILM's BayesMix with context
  length 0, i.e. a per-word linear interpolation of the components' probabilities with fixed
  prior weights (no posterior adaptation: the posterior over a context of 0 words is the prior).
  It is a :class:`motionlm.lm.mixture.MixtureScorer` in SRILM mode (one implementation for every
  mixture), so it scores with ``perplexity()`` and plans with the planner.

Weights: SRILM's ``-lambda L`` is the weight of the main (``-lm``) model, ``-mix-lambdaN`` that of
``-mix-lmN`` (N = 2..9), and ``-mix-lm`` gets the rest, ``1 - L - L2 - ... - L9``;
:func:`srilm_mix_weights` derives the per-model weights exactly so. For ``ngram -debug 2`` with
``-bayes 0`` SRILM prints one ``[Ngram]`` tag per component (``[2gram][2gram]``):
:func:`mixture_token_tags` gives those orders, :func:`format_tags` the text.

Both functions expect models read as SRILM reads them (``NgramLM.read_arpa(path, order=N)``: the
ARPA text rounded to float32); components may have different vocabularies (merged into one
``Vocabulary.build`` vocabulary; a word a component lacks has probability 0 under it, as in
SRILM's shared vocabulary) and different orders.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from motionlm.errors import ConfigError
from motionlm.lm.mixture import MixtureScorer, check_weights
from motionlm.lm.ngram.backoff import lp2p, nonevent_mask, p2lp, recompute_bows
from motionlm.lm.ngram.counts import ngram_ids
from motionlm.lm.ngram.model import F32, NEG_INF32, NgramLM, find_keys, ngram_tables
from motionlm.lm.ngram.rows import unique_rows
from motionlm.lm.scoring import BOS, EOS, UNK, Vocabulary

#: SRILM's MAX_MIX_LMS: -lm plus -mix-lm, -mix-lm2 .. -mix-lm9
MAX_MIX_LMS = 10


def srilm_mix_weights(lambda_: float = 0.5, mix_lambdas: Sequence[float] = ()) -> list[float]:
    """Per-model weights as ``ngram`` derives them from its options, in its double arithmetic.

    lambda_: ``-lambda`` (weight of ``-lm``; SRILM's default 0.5). mix_lambdas: ``-mix-lambda2``,
    ``-mix-lambda3``, ... in order (weights of ``-mix-lm2``, ...). Returns
    ``[lambda_, 1 - lambda_ - sum(mix_lambdas), *mix_lambdas]``: the weights of -lm, -mix-lm,
    -mix-lm2, ...

    Good: srilm_mix_weights(0.3) == [0.3, 0.7]
          srilm_mix_weights(0.5, [0.2]) -> [0.5, 0.3, 0.2]   (-mix-lm2 C -mix-lambda2 0.2)
    """
    extra = [float(x) for x in mix_lambdas]
    if len(extra) > MAX_MIX_LMS - 2:
        raise ConfigError(f"{len(extra)} -mix-lambdaN values: SRILM mixes at most {MAX_MIX_LMS} models "
                          "(-lm, -mix-lm, -mix-lm2 .. -mix-lm9)")
    w1 = 1.0 - float(lambda_)
    for x in extra:
        w1 -= x
    return [float(lambda_), w1, *extra]


# ==================================================================== a component in the union vocabulary
class _Component:
    """An NgramLM seen through the merged vocabulary: its explicit n-grams, its context nodes and
    SRILM's wordProbBO, all in merged-vocabulary ids, at most ``order`` long."""

    def __init__(self, lm: NgramLM, vocab: Vocabulary, order: int) -> None:
        self.lm = lm
        self.n = min(lm.order, order)
        self.to_lm = np.array([lm.vocab.get(t, -1) for t in vocab.tokens], dtype=np.int64)
        self.to_u = np.array([vocab.id(t) for t in lm.vocab.tokens], dtype=np.int64)

    def explicit(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """(ids (n, k), float32 log10 p) of the component's explicit k-grams (empty above its order)."""
        if k > self.n:
            return np.zeros((0, k), np.int64), np.zeros(0, F32)
        ids, lp, _ = self.lm.ngrams(k)
        return self.to_u[ids], lp

    def nodes(self, k: int) -> np.ndarray:
        """ids (n, k) of the component's context nodes of length k (SRILM's trie nodes)."""
        if k >= self.n:
            return np.zeros((0, k), np.int64)
        lm = self.lm
        rows = np.flatnonzero(lm.tables[k].node)
        return self.to_u[ngram_ids(lm.tables, k, rows, lm.base)]

    def _rows(self, ids: np.ndarray) -> np.ndarray:
        """Rows of the n-grams ``ids`` (component ids, -1 = a word the component lacks) in the
        component's table of their order; -1 where absent."""
        lm = self.lm
        B = lm.base
        r = ids[:, 0].copy()
        ok = r >= 0
        for t in range(1, ids.shape[1]):
            w = ids[:, t]
            pos, found = find_keys(lm.tables[t + 1].keys, np.where(ok, r, 0) * B + np.maximum(w, 0))
            ok &= found & (w >= 0)
            r = pos
        return np.where(ok, r, -1)

    def word_prob_bo(self, ctx: np.ndarray, words: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """SRILM's wordProbBO(word | context) for merged-vocabulary ids: (float32 log10 p, order of
        the n-gram used, 0 = none). ``ctx``: (n, L) ids, oldest first; only the last order-1 are
        used. Walks the context nodes most recent word first, stops at the first missing one, adds
        the backoff weights of the nodes past the longest n-gram found (float32)."""
        lm = self.lm
        T = lm.tables
        B = lm.base
        w = self.to_lm[words]
        known = w >= 0
        wk = np.maximum(w, 0)
        has1 = known & T[1].has[wk]
        lp = np.where(has1, T[1].logp[wk], NEG_INF32).astype(F32)
        found = has1.astype(np.int64)
        bow = np.zeros(len(w), dtype=F32)
        L = min(ctx.shape[1], self.n - 1)
        c = self.to_lm[ctx[:, ctx.shape[1] - L:]] if L else np.zeros((len(w), 0), np.int64)
        alive = np.ones(len(w), dtype=bool)
        for j in range(1, L + 1):
            if len(T[j].keys) == 0:  # no context of this length (nor longer)
                break
            r = self._rows(c[:, L - j:])  # the node of the j most recent context words
            alive &= r >= 0
            rr = np.where(alive, r, 0)
            bow = np.where(alive, (bow + T[j].bow[rr]).astype(F32), bow)
            hi = T[j + 1]
            if len(hi.keys) == 0:  # no n-gram of length j + 1 to find
                continue
            pos, fnd = find_keys(hi.keys, rr * B + wk)
            hit = alive & known & fnd & hi.has[pos]
            lp = np.where(hit, hi.logp[pos], lp).astype(F32)
            bow = np.where(hit, F32(0), bow).astype(F32)
            found = np.where(hit, j + 1, found)
        return (lp + bow).astype(F32), found


def _merge_pair(cur: _Component, new: _Component, lam: float, vocab: Vocabulary, N: int, events: np.ndarray,
                unk: bool, log: list[str]) -> NgramLM:
    """SRILM's Ngram::mixProbs(lm2, lambda) on (cur, new): every explicit n-gram of either gets
    ``lam * P_cur + (1 - lam) * P_new`` (both by back-off lookup in the unmerged models)."""
    explicit = {}
    for k in range(1, N + 1):
        a_ids, _ = cur.explicit(k)
        b_ids, _ = new.explicit(k)
        ids = unique_rows(np.concatenate([a_ids, b_ids], axis=0), len(vocab))
        ctx, w = ids[:, :-1], ids[:, -1]
        pa, _ = cur.word_prob_bo(ctx, w)
        pb, _ = new.word_prob_bo(ctx, w)
        explicit[k] = (ids, p2lp(lam * lp2p(pa) + (1.0 - lam) * lp2p(pb)), None)
    nodes = {k: cur.nodes(k) for k in range(1, N)}  # and the contexts of the explicit n-grams
    tables = ngram_tables(len(vocab), N, explicit, nodes)
    recompute_bows(vocab, tables, events, log)  # SRILM's recomputeBOWs after mixProbs
    return NgramLM(vocab, N, tables, unk=unk, estimation_log=log)


def _check_lms(lms, what: str) -> list[NgramLM]:
    lms = list(lms)
    if len(lms) < 2:
        raise ConfigError(f"{what}: give at least two NgramLM models to mix, got {len(lms)}")
    if len(lms) > MAX_MIX_LMS:
        raise ConfigError(f"{what}: {len(lms)} models; SRILM mixes at most {MAX_MIX_LMS} (-lm, -mix-lm .. -mix-lm9)")
    for i, lm in enumerate(lms):
        if not isinstance(lm, NgramLM):
            raise ConfigError(f"{what}: model {i} is a {type(lm).__name__}, not an NgramLM; mix arbitrary scorers "
                              "with motionlm.lm.mixture.MixtureScorer")
    return lms


def merge_static(lms: Sequence[NgramLM], lambdas: Sequence[float], *, order: int | None = None,
                 unk: bool | None = None, log: list | None = None) -> NgramLM:
    """SRILM's static mixture (``ngram -lm A -mix-lm B -lambda L ...`` without ``-bayes``): one
    back-off NgramLM, to score or to ``write_arpa`` (see the module doc).

    lms: the models in SRILM's order (-lm, -mix-lm, -mix-lm2, ...), read as SRILM reads them
    (``NgramLM.read_arpa(path, order=order)``). lambdas: one weight per model, each in [0, 1],
    summing to 1 (``srilm_mix_weights(L, [L2, ...])`` gives SRILM's). order: ``-order`` (default:
    the highest component order); n-grams above it are ignored. unk: ``-unk`` (an open vocabulary:
    ``<unk>`` is a word that takes left-over unigram mass); None: open when any component is.
    log: a list that receives SRILM's warnings (BOW numerator/denominator, distributing mass).

    Good: merge_static([a, b], srilm_mix_weights(0.3), order=3).write_arpa("mix.arpa")
    Bad:  merge_static([a, b], [0.3])    # one weight per model: [0.3, 0.7]
    """
    lms = _check_lms(lms, "merge_static")
    weights = check_weights(lambdas, len(lms), what="merge_static(lambdas=...)")
    N = max(lm.order for lm in lms) if order is None else order
    if isinstance(N, bool) or not isinstance(N, (int, np.integer)) or not 1 <= int(N) <= 9:
        raise ConfigError(f"merge_static(order={order!r}): the order must be an integer from 1 to 9")
    N = int(N)
    open_vocab = any(lm.open_vocabulary for lm in lms) if unk is None else bool(unk)
    vocab = _shared_vocabulary(lms)
    comps = [_Component(lm, vocab, N) for lm in lms]
    nonevent = nonevent_mask(vocab, open_vocab)
    known = np.zeros(len(vocab), dtype=bool)  # SRILM's vocabulary grows as each model is read
    for t in (BOS, EOS, UNK):
        known[vocab.id(t)] = True
    known[comps[0].to_u] = True
    logbuf: list[str] = log if log is not None else []
    cur = comps[0]
    total = weights[0]
    merged = None
    for i in range(1, len(comps)):
        total = total + weights[i]
        lam_new = 0.0 if weights[i] == 0.0 else weights[i] / total
        known[comps[i].to_u] = True
        merged = _merge_pair(cur, comps[i], 1.0 - lam_new, vocab, N, known & ~nonevent, open_vocab, logbuf)
        cur = _Component(merged, vocab, N)
    return merged


# ==================================================================== dynamic mixture (-bayes 0)
def dynamic_mixture(lms: Sequence[NgramLM], lambdas: Sequence[float]) -> MixtureScorer:
    """SRILM's ``ngram -lm A -mix-lm B -lambda L -bayes 0`` as a Scorer: per word,
    ``log10(sum_i w_i P_i(w | h))`` with the fixed prior weights (BayesMix with context length 0:
    no posterior), each component scoring with its own order and history, the sum in double and
    the result a float32 (SRILM's LogP). A word a component lacks has probability 0 under it.

    lms: models in SRILM's order; lambdas: one weight per model (``srilm_mix_weights``).
    For ``-debug 2`` tags see :func:`mixture_token_tags`.
    """
    lms = _check_lms(lms, "dynamic_mixture")
    vocab = lms[0].vocab
    if any(lm.vocab != vocab for lm in lms[1:]):
        vocab = _shared_vocabulary(lms)
    return MixtureScorer([_over_vocabulary(lm, vocab) for lm in lms], lambdas, srilm=True)


def _shared_vocabulary(lms: Sequence[NgramLM]) -> Vocabulary:
    """SRILM's one vocabulary of several models read in turn: every model's words (the static
    merge and the dynamic mixture both map their components into it)."""
    return Vocabulary.build(t for lm in lms for t in lm.vocab.tokens)


def _over_vocabulary(lm: NgramLM, vocab: Vocabulary) -> NgramLM:
    """``lm`` over the larger ``vocab`` (the same n-grams, probabilities and backoff weights), as
    SRILM reads every component into one shared vocabulary: a word ``lm`` lacks has no probability
    under it and, in a history, no context node, so ``lm``'s lookup stops there (seen through the
    mixture's vocabulary it would instead be ``lm``'s ``<unk>``, whose node an open vocabulary has)."""
    if lm.vocab == vocab:
        return lm
    to_u = np.array([vocab.id(t) for t in lm.vocab.tokens], dtype=np.int64)
    explicit = {}
    for k in range(1, lm.order + 1):
        ids, lp, bow = lm.ngrams(k)
        explicit[k] = (to_u[ids], lp, bow if k < lm.order else None)
    return NgramLM.from_ngrams(vocab, lm.order, explicit, unk=lm.open_vocabulary)


# ==================================================================== -debug 2 tags
def ngram_orders_used(lm: NgramLM, sentences: Sequence[Sequence[str]], *, vocab: Vocabulary | None = None,
                      srilm: bool = True) -> list[list[int]]:
    """For each sentence, for each word and the final ``</s>``, the length of the n-gram ``lm``
    scores it with (SRILM's ``[Ngram]`` tag; 0 prints ``[OOV]``), with ``ngram -ppl``'s history
    rules: ``<s>`` first, cut after an out-of-vocabulary word in a closed vocabulary.

    vocab: the vocabulary the text is mapped through first (a mixture's); a word in it but not in
    ``lm`` gets 0 and cuts the history (srilm=True, SRILM's shared vocabulary) or is scored as
    ``lm``'s ``<unk>`` (srilm=False, MixtureScorer's default rule).
    """
    voc = lm.vocab if vocab is None else vocab
    unk_v = voc.unk_id
    keep = lm.order - 1
    out: list[list[int]] = []
    for s in sentences:
        ctx: list[int] = [lm.vocab.bos_id]
        row: list[int] = []
        for w in [*s, EOS]:
            tok = voc.token(voc.get(w, unk_v))  # text word -> the vocabulary's token (OOV -> <unk>)
            t = lm.vocab.get(tok)
            if t is None and srilm:
                row.append(0)
                ctx = []
                continue
            if t is None:
                t = lm.vocab.unk_id
            _, n = lm.lookup(ctx, t)
            row.append(int(n))
            if t == lm.vocab.unk_id and not lm.open_vocabulary:
                ctx = []
            else:
                ctx = (ctx + [t])[-keep:] if keep else []
        out.append(row)
    return out


def mixture_token_tags(mixture: MixtureScorer, sentences: Sequence[Sequence[str]]) -> list[list[tuple]]:
    """The ``[Ngram]`` tags ``ngram -debug 2 -bayes 0`` prints for a mixture: for each sentence,
    for each word and ``</s>``, a tuple with one entry per component, the n-gram length it used
    (0 = ``[OOV]``; None for a component that is not an NgramLM: SRILM prints nothing for it).
    Format a tuple with :func:`format_tags`. Works for any MixtureScorer (dynamic_mixture's too).
    """
    sents = [list(s) for s in sentences]
    per_comp = []
    for comp in mixture.components:
        if isinstance(comp, NgramLM):
            per_comp.append(ngram_orders_used(comp, sents, vocab=mixture.vocab, srilm=mixture.srilm))
        else:
            per_comp.append(None)
    out = []
    for si, s in enumerate(sents):
        out.append([tuple(None if pc is None else pc[si][j] for pc in per_comp) for j in range(len(s) + 1)])
    return out


def format_tags(orders: Sequence[int | None]) -> str:
    """``(2, 3)`` -> ``"[2gram][3gram]"``; 0 -> ``"[OOV]"``; None entries print nothing."""
    return "".join("[OOV]" if o == 0 else f"[{o}gram]" for o in orders if o is not None)


__all__ = ["merge_static", "dynamic_mixture", "srilm_mix_weights", "mixture_token_tags", "ngram_orders_used",
           "format_tags", "MAX_MIX_LMS"]
