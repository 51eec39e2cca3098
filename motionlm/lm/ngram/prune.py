"""Relative-entropy pruning of a backoff n-gram model, exactly as SRILM 1.7.3's ``-prune``.

The criterion is Stolcke's (1998, "Entropy-based pruning of backoff language models"): an explicit
n-gram probability p(w|h) is dropped when replacing it by its backoff estimate BOW'(h) p(w|h')
changes the model's (training-set) perplexity by less than the threshold, relative:

    BOW(h)  = num(h) / den(h),  num(h) = 1 - sum_x p(x|h),  den(h) = 1 - sum_x p_BO(x|h')
    BOW'(h) = (num(h) + p(w|h)) / (den(h) + p(w|h'))          (the weight once w is removed)
    dH      = -P(h) * ( p(w|h) * [log p(w|h') + log BOW'(h) - log p(w|h)]
                        + num(h) * [log BOW'(h) - log BOW(h)] )
    prune  <=>  10**dH - 1 < threshold                         (all logs base 10)

where h' is h without its oldest word, the sums run over the words with an explicit probability
in context h, and P(h) is the marginal probability of the context under the model itself
(SRILM's ``LM::contextProb``: the chain p(h1) p(h2|h1) ... with ``</s>`` standing in for a leading
``<s>`` and zero-probability non-events skipped).  Every n-gram is judged against the *unpruned*
model (the numerator and denominator of a context are computed once, before any of its n-grams is
removed), so the decisions do not depend on the order the n-grams are visited in.

What SRILM's ``Ngram::pruneProbs(threshold, minorder)`` does, step by step, and this module with it:

1. Orders are visited from the highest down to ``minorder`` (contexts of length N-1 down to
   max(1, minorder-1)); unigrams are never pruned.  ``minorder`` 0 prunes nothing at all (SRILM
   stores it unsigned, so ``minorder - 1`` wraps round), but the weights are still recomputed (5).
2. A context whose BOW numerator is negative is skipped; one whose denominator is ~0 first has its
   probabilities rescaled to sum to 1 (``computeBOW``).
3. An n-gram that is itself a context node (a prefix of a surviving longer n-gram, or a suffix
   path of one) is never removed, so the ARPA invariant "every prefix of an n-gram is an n-gram"
   holds without ``fixupProbs``.
4. A context node all of whose n-grams were removed, and which is no longer on the suffix path of
   a longer context, is deleted: its n-gram stays, but without a backoff weight.
5. Finally every backoff weight is recomputed (``recomputeBOWs``: the leftover unigram mass is
   spread as in estimation, then the weights of orders 1..N-1 in increasing order).

Arithmetic follows SRILM's types: log probabilities (``LogP``) are float32, probabilities and the
entropy change double, in the same order of operations.  Nothing else happens before SRILM writes
the model (``ngram-count -prune`` writes the pruned model directly; ``ngram -prune -write-lm``
likewise), so the result written with ``write_arpa`` is SRILM's file.
"""

from __future__ import annotations

import math
from numbers import Integral, Real

import numpy as np

from motionlm.errors import ConfigError
from motionlm.lm.ngram.backoff import bo_lookup, bow_terms, lp2p, nonevent_mask, recompute_bows
from motionlm.lm.ngram.model import F32, NEG_INF32, NgramLM, compact_tables

__all__ = ["prune"]


class _Model:
    """An NgramLM's tables with copied values (keys/suffix shared: pruning never changes them)."""

    def __init__(self, lm: NgramLM) -> None:
        self.N = lm.order
        self.B = lm.base
        self.vocab = lm.vocab
        self.tables = [t.copy_values() for t in lm.tables]
        self.nonevent = nonevent_mask(self.vocab, lm.open_vocabulary)

    def backoff(self, ctx_rows: np.ndarray, L: int, words: np.ndarray) -> np.ndarray:
        """wordProbBO(word | context) for contexts given as rows of order L (float32)."""
        return bo_lookup(self.tables, self.B, ctx_rows, L, words)

    def context_probs(self, upto: int) -> list:
        """SRILM's contextProb(h) (float32 log10 P(h)) for every row of orders 1..upto: the chain
        P(h1) P(h2|h1) ... accumulated oldest word first, a leading <s> scored as </s>, a
        non-event with probability 0 skipped (upto >= 1)."""
        B, bos, eos = self.B, self.vocab.bos_id, self.vocab.eos_id
        cp: list = [np.zeros(1, F32)]
        w = np.arange(B, dtype=np.int64)
        w = np.where(w == bos, eos, w)
        wp = self.backoff(np.zeros(0, np.int64), 0, w)
        skip = (wp == NEG_INF32) & self.nonevent[w]
        cp.append((F32(0) + np.where(skip, F32(0), wp)).astype(F32))
        for k in range(2, upto + 1):
            par = self.tables[k].keys // B
            w = self.tables[k].keys % B
            wp = self.backoff(par, k - 1, w)
            skip = (wp == NEG_INF32) & self.nonevent[w]
            cp.append((cp[k - 1][par] + np.where(skip, F32(0), wp)).astype(F32))
        return cp

    def bow_terms(self, i: int, log: list):
        """computeBOW for every context node of order i >= 1 (backoff.bow_terms)."""
        return bow_terms(i, self.tables, self.vocab, log, self.tables[i].node)

    def recompute_bows(self, log: list) -> None:
        """recomputeBOWs (backoff.recompute_bows): the leftover unigram mass, then every context's weight."""
        recompute_bows(self.vocab, self.tables, ~self.nonevent, log)

    # ------------------------------------------------------------ pruneProbs
    def prune_order(self, i: int, threshold: float, cp: np.ndarray, log: list) -> int:
        """One pass of pruneProbs: the (i+1)-grams of every order-i context node."""
        hi = i + 1
        ctx, nxt = self.tables[i], self.tables[hi]
        num, den, fail, rows, par, w, bo = self.bow_terms(i, log)
        ok = ctx.node & ~fail
        p = nxt.logp[rows]
        bow_h = ctx.bow[par]
        numr, denr = num[par], den[par]
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            new_bow = (np.log10(numr + lp2p(p)) - np.log10(denr + lp2p(bo))).astype(F32)
            delta_prob = ((bo + new_bow).astype(F32) - p).astype(F32)
            delta_h = -lp2p(cp[par]) * (lp2p(p) * delta_prob.astype(np.float64)
                                         + numr * (new_bow - bow_h).astype(F32).astype(np.float64))
            perp_change = lp2p(delta_h) - 1.0
            pruned = ok[par] & (perp_change < threshold)
        if hi < self.N:
            pruned &= ~nxt.node[rows]  # an n-gram that is a context node stays
        nxt.has[rows[pruned]] = False
        n_pruned = int(pruned.sum())
        # a context left without n-grams, and on no longer context's suffix path, is removed
        n_ctx = len(ctx.keys)
        left = np.bincount(par[~pruned], minlength=n_ctx) > 0
        if hi < self.N:
            left[nxt.suffix[nxt.node]] = True
        gone = ok & ~left
        ctx.node[gone] = False
        ctx.bow[gone] = F32(0)
        if n_pruned:
            log.append(f"pruned {n_pruned} {hi}-grams")
        return n_pruned


def _check_args(lm, threshold, min_order) -> tuple[float, int]:
    if not isinstance(lm, NgramLM):
        raise ConfigError(f"prune(lm=...): expected an NgramLM (from estimate() or NgramLM.read_arpa), got {type(lm).__name__}")
    if isinstance(threshold, bool) or not isinstance(threshold, Real):
        raise ConfigError(f"prune: threshold={threshold!r} must be a number: the largest relative perplexity "
                          "increase an n-gram may cause and still be pruned (SRILM's -prune, e.g. 1e-8 .. 1e-4)")
    threshold = float(threshold)
    if not math.isfinite(threshold) or threshold < 0:
        raise ConfigError(f"prune: threshold={threshold!r} must be finite and >= 0 (0 prunes nothing; "
                          "typical values are 1e-8 .. 1e-4)")
    if isinstance(min_order, bool) or not isinstance(min_order, Integral) or int(min_order) < 0:
        raise ConfigError(f"prune: min_order={min_order!r} must be an integer >= 0: the shortest n-grams that may be "
                          "pruned (SRILM's -minprune, default 2; unigrams are never pruned)")
    return threshold, int(min_order)


def prune(lm: NgramLM, threshold: float, *, min_order: int = 2, log: list | None = None) -> NgramLM:
    """A new model: ``lm`` pruned as SRILM's ``-prune threshold -minprune min_order`` does.

    threshold: an n-gram is removed when doing so raises the model's perplexity by a relative
    amount below it (Stolcke 1998; see the module doc). 0 returns an unchanged copy (SRILM does
    not prune at all then). min_order: n-grams shorter than this are kept (default 2, SRILM's;
    unigrams are never pruned; 0 prunes nothing but still renormalises, as SRILM does).
    log: a list that receives SRILM's ``-debug 1`` lines (``pruned 123 3-grams``) and warnings.

    Good: prune(estimate(sents, order=3, smoothing="kn"), 1e-5)
    Bad:  prune(lm, -1e-5)   # ConfigError: the threshold must be >= 0
    """
    threshold, min_order = _check_args(lm, threshold, min_order)
    logbuf: list = log if log is not None else []
    m = _Model(lm)
    if threshold == 0:  # SRILM only calls pruneProbs for a non-zero threshold
        return NgramLM(lm.vocab, lm.order, m.tables, unk=lm.open_vocabulary, estimation_log=lm.estimation_log,
                       discounts=lm.discounts, file_counts=lm.file_counts)
    N = m.N
    lowest = max(1, min_order - 1) if min_order >= 1 else N  # minorder 0: (unsigned) 0 - 1 wraps: no pass
    if lowest <= N - 1:
        cp = m.context_probs(N - 1)  # all passes see the unpruned lower orders: compute P(h) once
        for i in range(N - 1, lowest - 1, -1):
            m.prune_order(i, threshold, cp[i], logbuf)
    m.recompute_bows(logbuf)
    return NgramLM(lm.vocab, N, compact_tables(m.tables, m.B), unk=lm.open_vocabulary,
                   estimation_log=lm.estimation_log, discounts=lm.discounts)
