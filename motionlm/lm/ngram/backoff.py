"""SRILM's backoff weights and backoff lookup over a model's tables (``model.OrderTable``), shared
by estimation (``estimation.py``), pruning (``prune.py``) and the static mixture (``mix.py``):

- :func:`bo_lookup`: wordProbBO, vectorised over (context row, word) pairs;
- :func:`bow_terms` / :func:`compute_bows`: computeBOW / computeBOWs(k) for k >= 1 (numerators,
  denominators, the zero-denominator rescaling, the -99 bow of a negative numerator);
- :func:`distribute_unigram_mass`: computeBOWs(0), i.e. distributeProb of the leftover unigram mass;
- :func:`recompute_bows`: recomputeBOWs (after pruning or mixing);
- SRILM's conversions (:func:`lp2p`, :func:`p2lp`), non-events (:func:`nonevent_mask`) and the
  context text of its warnings (:func:`context_text`).

The routines work in place on the tables' value arrays, in SRILM's float32/double arithmetic and
order of operations (see ``model.py`` and shared/docs/srilm-compat.md).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from motionlm.lm.ngram.counts import PAUSE, ngram_ids
from motionlm.lm.ngram.discount import PROB_EPSILON
from motionlm.lm.ngram.model import F32, NEG_INF32, OrderTable, context_spans, find_keys
from motionlm.lm.scoring import Vocabulary

LN10 = math.log(10.0)


def lp2p(logp) -> np.ndarray:
    """SRILM's LogPtoProb: exp(logp * M_LN10) in double, from a float32 log10 value."""
    return np.exp(np.asarray(logp, dtype=np.float64) * LN10)


def p2lp(p) -> np.ndarray:
    """SRILM's ProbToLogP: float32(log10(p)) (log10 0 = -inf)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.log10(np.asarray(p, dtype=np.float64)).astype(F32)



def bo_lookup(tables: Sequence[OrderTable], base: int, ctx_rows: np.ndarray, L: int, words: np.ndarray) -> np.ndarray:
    """SRILM's wordProbBO(word | context), vectorised, for contexts given as rows of order L (L = 0:
    no context), float32: the probability of the longest suffix with an explicit p, plus the
    weights of the longer context nodes, accumulated in SRILM's order."""
    words = np.asarray(words, dtype=np.int64)
    uni = tables[1]
    lp = np.where(uni.has[words], uni.logp[words], NEG_INF32).astype(F32)
    acc = np.zeros(len(words), dtype=F32)
    if L == 0 or len(words) == 0:
        return (lp + acc).astype(F32)
    chain = [None] * (L + 1)
    chain[L] = np.asarray(ctx_rows, dtype=np.int64)
    for j in range(L, 1, -1):
        chain[j - 1] = tables[j].suffix[chain[j]]
    for j in range(1, L + 1):
        r = chain[j]
        hi = tables[j + 1]
        acc = (acc + tables[j].bow[r]).astype(F32)
        pos_c, ok = find_keys(hi.keys, r * base + words)
        ok &= hi.has[pos_c]
        lp = np.where(ok, hi.logp[pos_c], lp)
        acc = np.where(ok, F32(0), acc).astype(F32)
    return (lp + acc).astype(F32)



def nonevent_mask(vocab: Vocabulary, open_vocabulary: bool) -> np.ndarray:
    """SRILM's non-events over the word ids: ``<s>``, ``-pau-`` and, in a closed vocabulary, ``<unk>``."""
    nonevent = np.zeros(len(vocab), dtype=bool)
    nonevent[vocab.bos_id] = True
    pau = vocab.get(PAUSE)
    if pau is not None:
        nonevent[pau] = True
    if not open_vocabulary:
        nonevent[vocab.unk_id] = True
    return nonevent


def context_text(vocab: Vocabulary, tables: Sequence[OrderTable], k: int, row: int, base: int) -> str:
    """The order-k context at ``row`` as SRILM prints it: most recent word first."""
    ids = ngram_ids(tables, k, [row], base)[0]
    return " ".join(vocab.token(int(t)) for t in ids[::-1])


def bow_terms(k: int, tables: Sequence[OrderTable], vocab: Vocabulary, log: list, contexts=None):
    """SRILM's computeBOW for the order-k contexts (k >= 1; ``contexts``: a mask over the order-k
    rows, None = all of them), vectorised: per row, the numerator ``1 - sum p(w|h)`` and denominator
    ``1 - sum p_BO(w|h')`` over the explicit words w of context h (h' = h without its oldest word),
    each clipped to 0 within Prob_Epsilon of it.

    - denominator < Prob_Epsilon with a numerator > Prob_Epsilon: the backoff distribution has no
      mass left, so the context's probabilities are rescaled (in ``tables[k + 1].logp``, in place)
      to sum to 1; numerator and denominator become 0 (bow 0);
    - else a negative numerator: ``fail`` (an improper context; computeBOWs gives it bow -99);
    - else a denominator <= 0: numerator and denominator 0 (bow 0). (SRILM's "denominator <= 0 with
      a numerator > Prob_Epsilon" failure cannot happen after the rescaling case.)

    Warnings go to ``log`` as SRILM prints them: the negative numerators, then the rescaled contexts,
    each in row order. Returns ``(num, den, fail, rows, par, words, lower)``: per order-k row the
    numerator, denominator and failure flag; per explicit (k+1)-gram its row, context row, word and
    float32 backoff probability p_BO(w|h')."""
    n_ctx = len(tables[k].keys)
    num, den, fail, rows, par, w, lower, failed, rescaled = _bow_span(k, tables, vocab, contexts, 0, len(tables[k + 1].keys), 0, n_ctx)
    log.extend(failed)
    log.extend(rescaled)
    return num, den, fail, rows, par, w, lower


def _bow_span(k: int, tables: Sequence[OrderTable], vocab: Vocabulary, contexts, r0: int, r1: int, c0: int, c1: int):
    """:func:`bow_terms` over one span of ``model.context_spans``: the (k+1)-gram rows ``r0:r1``,
    which are those of the contexts ``c0:c1``. Returns its tuple with the per-context arrays over
    ``c0:c1`` (rows and context rows stay the table's), then the span's two lists of warnings."""
    B = len(vocab)
    hi = tables[k + 1]
    n_ctx = c1 - c0
    rows = np.flatnonzero(hi.has[r0:r1])
    rows += r0
    key = hi.keys[rows]
    par = key // B
    w = key % B
    del key
    lower = bo_lookup(tables, B, tables[k].suffix[par], k - 1, w)
    local = par - c0
    num = 1.0 - np.bincount(local, weights=lp2p(hi.logp[rows]), minlength=n_ctx)
    den = 1.0 - np.bincount(local, weights=lp2p(lower), minlength=n_ctx)
    num = np.where(np.abs(num) < PROB_EPSILON, 0.0, num)
    den = np.where(np.abs(den) < PROB_EPSILON, 0.0, den)
    ctx = np.ones(n_ctx, dtype=bool) if contexts is None else contexts[c0:c1]
    rescale = ctx & (den < PROB_EPSILON) & (num > PROB_EPSILON)
    fail = ctx & ~rescale & (num < 0)
    zero = ctx & ~rescale & ~fail & (den <= 0)
    failed = [f"BOW numerator for context \"{context_text(vocab, tables, k, int(ci) + c0, B)}\" is {num[ci]:g} < 0"
              for ci in np.flatnonzero(fail)]
    rescaled = []
    if rescale.any():
        scale = np.zeros(n_ctx, dtype=F32)
        scale[rescale] = -p2lp(1.0 - num[rescale])
        sel = rescale[local]
        hi.logp[rows[sel]] = (hi.logp[rows[sel]] + scale[local[sel]]).astype(F32)
        rescaled = [f"BOW denominator for context \"{context_text(vocab, tables, k, int(ci) + c0, B)}\" is zero; "
                    "scaling probabilities to sum to 1" for ci in np.flatnonzero(rescale)]
    num = np.where(rescale | zero, 0.0, num)
    den = np.where(rescale | zero, 0.0, den)
    return num, den, fail, rows, par, w, lower, failed, rescaled


def compute_bows(k: int, tables: Sequence[OrderTable], vocab: Vocabulary, log: list, contexts=None) -> None:
    """SRILM's computeBOWs(k) for k >= 1: :func:`bow_terms`, then ``tables[k].bow`` (in place) =
    log10 numerator - log10 denominator, 0 where both are below Prob_Epsilon, -inf (-99) for a failed
    context; 0 for the rows outside ``contexts``. Done one span of contexts at a time
    (``model.context_spans``: the same sums, a span's temporaries), the warnings as bow_terms
    gives them."""
    failed: list[str] = []
    rescaled: list[str] = []
    bow = tables[k].bow
    for r0, r1, c0, c1 in context_spans(tables[k + 1].keys, len(vocab), len(tables[k].keys)):
        num, den, fail, *_, f, r = _bow_span(k, tables, vocab, contexts, r0, r1, c0, c1)
        failed += f
        rescaled += r
        with np.errstate(divide="ignore", invalid="ignore"):
            b = (np.log10(num) - np.log10(den)).astype(F32)
        b[(num < PROB_EPSILON) & (den < PROB_EPSILON)] = 0
        b[fail] = NEG_INF32
        if contexts is not None:
            b[~contexts[c0:c1]] = 0
        bow[c0:c1] = b
    log.extend(failed)
    log.extend(rescaled)


def distribute_unigram_mass(uni: OrderTable, events, log: list, *, sequential_sum: bool = False) -> None:
    """SRILM's computeBOWs(0): the unigrams' leftover mass ``1 - sum p(w)`` (0 within Prob_Epsilon)
    is distributeProb'ed, in place (``uni``: the order-1 table): split evenly over the event
    words (``events``) without a probability (zerotons; with no mass they get log 0), or, when there
    are none, added evenly to every event word. A negative mass is only reported.

    sequential_sum: add the probabilities up strictly left to right (estimation does, as for every
    context's numerator) rather than with numpy's pairwise sum (mixing and pruning); the two may
    differ in the last bit of the mass, so each caller keeps its own."""
    logp, has = uni.logp, uni.has
    p = lp2p(logp[has])
    total = float(np.bincount(np.zeros(len(p), np.intp), weights=p, minlength=1)[0]) if sequential_sum else float(np.sum(p))
    mass = 1.0 - total
    if abs(mass) < PROB_EPSILON:
        mass = 0.0
    if mass < 0:
        log.append(f"BOW numerator for context \"\" is {mass:g} < 0")
        return
    zeroton = events & ~(has & (logp != NEG_INF32))
    nz = int(zeroton.sum())
    if nz:
        if mass > 0:
            log.append(f"warning: distributing {mass:g} left-over probability mass over {nz} zeroton words")
        logp[zeroton] = p2lp(mass / nz)
        has[zeroton] = True
    else:
        n_words = int(events.sum())
        if mass > 0:
            log.append(f"warning: distributing {mass:g} left-over probability mass over all {n_words} words")
        idx = np.flatnonzero(events)
        logp[idx] = p2lp(lp2p(logp[idx]) + mass / n_words)


def recompute_bows(vocab: Vocabulary, tables: Sequence[OrderTable], events, log: list) -> None:
    """SRILM's recomputeBOWs, in place, on the tables of orders 0..N: :func:`distribute_unigram_mass`
    over ``events``, then :func:`compute_bows` for the context nodes of orders 1 .. N-1, shortest
    first (the longer contexts' denominators use the shorter ones' new weights)."""
    distribute_unigram_mass(tables[1], events, log)
    for k in range(1, len(tables) - 1):
        compute_bows(k, tables, vocab, log, tables[k].node)

