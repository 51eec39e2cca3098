"""SRILM-exact estimation of a backoff n-gram model: ``ngram-count``'s estimate2 (discounting per
order, the retries, the leftover mass, the backoff weights) and fixupProbs (every context node
gets a probability), over the counts of ``counts.py`` with the discounts of ``discount.py``.

:func:`estimate` counts token lists, :func:`estimate_counts` takes counts already made;
:func:`resolve_specs` turns their arguments into one :class:`OrderSpec` per order. The model is an
:class:`~motionlm.lm.ngram.model.NgramLM`; its backoff weights come from ``backoff.py``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from motionlm.errors import ConfigError, EstimationError
from motionlm.lm.ngram.arpa import _gc_paused
from motionlm.lm.ngram.backoff import (
    bo_lookup, compute_bows, context_text, distribute_unigram_mass, lp2p, nonevent_mask, p2lp,
)
from motionlm.lm.ngram.counts import (
    MAX_ORDER, CountTable, NgramCounts, count_sentences, kn_modified_counts, srilm_trie_rows,
)
from motionlm.lm.ngram.discount import (
    DEFAULT_ADDSMOOTH, DEFAULT_CDISCOUNT, DEFAULT_GTMAX, DEFAULT_GTMIN, METHODS, PROB_EPSILON, Discount,
    estimate_discount,
)
from motionlm.lm.ngram.model import F32, NEG_INF32, SPAN_ROWS, NgramLM, OrderTable, compact_tables, context_spans
from motionlm.lm.scoring import BOS, EOS


@dataclass(frozen=True)
class OrderSpec:
    """The resolved estimation settings of one order."""

    method: str
    interpolate: bool
    gtmin: int
    gtmax: int
    constant: float = 0.0  # cdiscount's D, addsmooth's delta


def resolve_specs(order: int, smoothing, interpolate, cutoffs, gtmax, cdiscount=None, addsmooth=None) -> list[OrderSpec]:
    """Resolve estimate()'s arguments into one OrderSpec per order 1..order (SRILM's defaults).

    ``interpolate`` is kept for every method, as SRILM keeps it: for Good-Turing and additive
    smoothing the lower-order weight is zero, so it changes no probability (only which retry
    SRILM's estimator tries first)."""
    if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or not 1 <= int(order) <= MAX_ORDER:
        raise ConfigError(f"order={order!r}: the n-gram order must be an integer from 1 to {MAX_ORDER} (SRILM's maximum)")
    order = int(order)

    def per_order(value, name, default, cast, allowed=None):
        out = {}
        if isinstance(value, Mapping):
            for k in value:
                if not isinstance(k, (int, np.integer)) or not 1 <= int(k) <= MAX_ORDER:
                    raise ConfigError(f"{name}: order {k!r} is not an integer from 1 to {MAX_ORDER}")
            for k in range(1, order + 1):
                out[k] = cast(value.get(k, default(k)))
        else:
            for k in range(1, order + 1):
                out[k] = cast(value if value is not None else default(k))
        if allowed is not None:
            for k, v in out.items():
                if v not in allowed:
                    raise ConfigError(f"{name}={v!r} (order {k}): expected one of {', '.join(allowed)}")
        return out

    meth = per_order(smoothing, "smoothing", lambda k: "gt", lambda v: str(v).lower(), METHODS)
    interp = per_order(interpolate, "interpolate", lambda k: False, bool)
    if isinstance(cutoffs, str):
        if cutoffs == "default":
            mins = {k: DEFAULT_GTMIN[k] for k in range(1, order + 1)}
        elif cutoffs == "none":
            mins = {k: 1 for k in range(1, order + 1)}
        else:
            raise ConfigError(f"cutoffs={cutoffs!r}: expected 'default', 'none' or a mapping {{order: min count}}")
    elif isinstance(cutoffs, Mapping):
        mins = per_order(cutoffs, "cutoffs", lambda k: DEFAULT_GTMIN[k], int)
    else:
        raise ConfigError(f"cutoffs={cutoffs!r}: expected 'default', 'none' or a mapping {{order: min count}}")
    maxs = per_order(gtmax, "gtmax", lambda k: DEFAULT_GTMAX[k], int)
    for k in range(1, order + 1):
        if mins[k] < 0 or maxs[k] < 0:
            raise ConfigError(f"gt{k}min={mins[k]}, gt{k}max={maxs[k]}: counts must be >= 0")

    def constant(v) -> float:
        if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) or not math.isfinite(float(v)) or v < 0:
            raise ConfigError(f"discount constant {v!r}: expected a finite number >= 0 (cdiscount D in [0, 1], addsmooth delta)")
        return float(v)

    cd = per_order(cdiscount, "cdiscount", lambda k: DEFAULT_CDISCOUNT, constant)
    ad = per_order(addsmooth, "addsmooth", lambda k: DEFAULT_ADDSMOOTH, constant)
    for k in range(1, order + 1):
        if meth[k] == "cdiscount" and cd[k] > 1:
            raise ConfigError(f"cdiscount={cd[k]} (order {k}): absolute discounting subtracts D in [0, 1] from every count")
    return [OrderSpec(meth[k], interp[k], mins[k], maxs[k],
                      cd[k] if meth[k] == "cdiscount" else ad[k] if meth[k] == "addsmooth" else 0.0)
            for k in range(1, order + 1)]


def estimate(
    sentences,
    *,
    order: int = 3,
    smoothing="gt",
    interpolate=False,
    cutoffs="default",
    gtmax=None,
    unk: bool = False,
    vocab=None,
    log: list | None = None,
    cdiscount=None,
    addsmooth=None,
) -> NgramLM:
    """Estimate a backoff n-gram model exactly as SRILM 1.7.3's ``ngram-count`` does.

    sentences: list of token lists (an explicit ``<s>`` first / ``</s>`` last is not doubled, as in SRILM). smoothing: 'gt' | 'wb' | 'kn' | 'ukn' |
    'cdiscount' | 'addsmooth', or a mapping {order: method} (other orders Good-Turing), like
    -wbdiscount3. interpolate: bool or {order: bool}. cutoffs: 'default' (SRILM's gtNmin: 1, 1, 2,
    2, ...), 'none' (all 1) or {order: gtNmin} over the defaults. gtmax: None (SRILM's gtNmax: 1,
    7, 7, ...) or {order: max}. cdiscount: absolute discounting's D in [0, 1] (float or {order: D},
    default 0.5; SRILM -cdiscount[N]); addsmooth: additive smoothing's delta (default 1; SRILM
    -addsmooth[N]). unk: open vocabulary (<unk> is a word). vocab: a fixed word list (training
    words outside it become <unk>). log: a list that receives the lines ``ngram-count -debug 1``
    prints.

    Good: estimate([["a", "b"], ["b", "a"]], order=2, smoothing="wb")
    Bad:  estimate("a b", ...)   # sentences must be lists of tokens

    Raises EstimationError (SRILM's message) where SRILM fails, ConfigError for bad arguments.
    """
    if isinstance(sentences, (str, bytes)):
        raise ConfigError("estimate(sentences=...): expected a list of token lists, got a string; split the text into sentences of tokens")
    sents = []
    for i, s in enumerate(sentences):
        if isinstance(s, (str, bytes)):
            raise ConfigError(f"estimate: sentence {i} is a string ({s[:30]!r}); give each sentence as a list of tokens")
        if s:
            sents.append(s if isinstance(s, list) else list(s))
    if any(not isinstance(w, str) or not w for s in sents[:1000] for w in s):
        sents = [[str(w) for w in s if str(w)] for s in sents]
        sents = [s for s in sents if s]
    # SRILM adds <s> and </s> only where a sentence lacks them: explicit ones are not doubled
    if any(s[0] == BOS or s[-1] == EOS for s in sents):
        sents = [t for t in map(_strip_tags, sents) if t]
    specs = resolve_specs(order, smoothing, interpolate, cutoffs, gtmax, cdiscount, addsmooth)
    if not sents:
        raise EstimationError("no training sentences: every sentence is empty; give at least one non-empty sentence")
    with _gc_paused():  # bulk arrays and the sentences' lists: no cycles, nothing for the collector to find
        held = [count_sentences(sents, len(specs), None if vocab is None else [str(w) for w in vocab])]
        return _estimate(held, specs, unk=unk, log=log)


def _strip_tags(s: list) -> list:
    if s and s[0] == BOS:
        s = s[1:]
    if s and s[-1] == EOS:
        s = s[:-1]
    return s


def estimate_counts(
    counts: NgramCounts,
    *,
    order: int | None = None,
    smoothing="gt",
    interpolate=False,
    cutoffs="default",
    gtmax=None,
    unk: bool = False,
    log: list | None = None,
    cdiscount=None,
    addsmooth=None,
) -> NgramLM:
    """:func:`estimate` from counts already made (``ngram-count -read COUNTS``; see
    ``counts.read_counts`` and ``counts.count_sentences``); ``order`` defaults to the counts' order
    and may not exceed it.

    ``counts`` may be the one-element list ``[counts]``, which this function empties (as
    ``counts.count_ngrams`` empties its list): where it then holds the only reference, each order's
    count array is freed once estimation has read it (``ngram-count``'s peak memory). The counts
    themselves are never changed."""
    if isinstance(counts, list):
        if len(counts) != 1 or not isinstance(counts[0], NgramCounts):
            raise ConfigError(f"estimate_counts: expected NgramCounts or a list holding one, got a list of {len(counts)}")
        counts = counts.pop()
    n = counts.order if order is None else order
    specs = resolve_specs(n, smoothing, interpolate, cutoffs, gtmax, cdiscount, addsmooth)
    if len(specs) > counts.order:
        raise ConfigError(f"order={n}: the counts hold n-grams up to order {counts.order} only")
    if len(specs) < counts.order:
        counts = NgramCounts(counts.vocab, counts.tables[: len(specs) + 1], counts.oovs,
                             None if counts.zero_rows is None else counts.zero_rows[: len(specs) + 1])
    if not any(int(t.counts.sum()) for t in counts.tables[1:]):  # unigrams alone may be missing (SRILM spreads their mass)
        raise EstimationError("no n-gram counts: the counts are empty; give a counts file with 'w1 ... wk<TAB>count' lines")
    held = [counts]
    del counts  # _estimate's list holds the only reference this function had
    with _gc_paused():
        return _estimate(held, specs, unk=unk, log=log)


def _estimate(held: list, specs: list[OrderSpec], *, unk: bool, log: list | None) -> NgramLM:
    """SRILM's estimate2 over counted n-grams (see estimate). ``held`` is the list ``[counts]``,
    which this function empties: where it holds the only reference to the counts (the command
    line's, estimate's own), every order's count array is freed once read, and the backoff model's
    tables are made one order at a time; each order's probabilities and backoff weights are computed
    one span of whole contexts at a time (``model.context_spans``: the same per-context sums, to the
    last bit), so that the peak memory is the count tables plus one span's temporaries."""
    counts = held.pop()
    N = len(specs)
    logbuf: list[str] = log if log is not None else []
    voc = counts.vocab
    tables = list(counts.tables)  # ours: an order's counts are dropped from it once read (see release)
    zero_rows = counts.zero_rows
    del counts
    B = len(voc)
    bos, eos, unk_id = voc.bos_id, voc.eos_id, voc.unk_id
    nonevent = nonevent_mask(voc, unk)
    V = int(B - nonevent.sum())

    in_trie = srilm_trie_rows(tables, N, B, zero_rows)
    del zero_rows

    # ---- counts used per order (KN-modified below the top order) and the discounts
    def used_counts(k: int) -> np.ndarray:  # made again where needed: one order's array alive at a time
        modified = specs[k - 1].method in ("kn", "ukn") and k < N
        return kn_modified_counts(tables, k, nonevent, B) if modified else tables[k].counts

    def release(k: int) -> None:  # order k's counts are read no more: only its keys and suffixes stay
        tables[k] = CountTable(k, tables[k].keys, None, tables[k].suffix, B)

    discounts: list[Discount] = []
    for k in range(1, N + 1):
        sp = specs[k - 1]
        modified = sp.method in ("kn", "ukn") and k < N
        c = used_counts(k)
        ev = nonevent[tables[k].words]
        np.logical_not(ev, out=ev)
        ev &= c > 0
        if in_trie[k] is not None:
            ev &= in_trie[k]
        try:
            d = estimate_discount(sp.method, k, c[ev], gtmin=sp.gtmin, gtmax=sp.gtmax,
                                  interpolate=sp.interpolate, modified=modified, constant=sp.constant, vocab_size=V)
        except EstimationError as e:
            logbuf.extend(getattr(e, "log", ()))
            raise
        logbuf.extend(d.log)
        discounts.append(d)
        del c, ev

    # ---- the model's tables over the count tables' rows, made as each order is reached
    tabs: list = [OrderTable.root()] + [None] * N
    cu = [np.zeros(1, bool)]  # per row of order k < N: the n-gram holds <unk> (closed vocabulary only)
    uniform_lp = F32(-math.log10(V))

    # Each order's arrays are made one span of contexts at a time and freed before the backoff
    # weights: the working set is one span's, not the sum of every order's temporaries.
    for k in range(1, N + 1):
        t = tables[k]
        disc = discounts[k - 1]
        n_ctx = len(tables[k - 1])
        tabs[k] = OrderTable.blank(t.keys, t.suffix)
        used = used_counts(k)
        if k > 1:
            prev = tables[k - 1]
            skip_ctx = cu[k - 1].copy() if not unk else np.zeros(n_ctx, bool)
            for r0 in range(0, n_ctx, SPAN_ROWS):  # contexts ending in </s>
                skip_ctx[r0:r0 + SPAN_ROWS] |= prev.keys[r0:r0 + SPAN_ROWS] % B == eos
            n_disc_ctx = int(np.count_nonzero(skip_ctx & (prev.counts > 0)))
            del prev
        else:
            n_disc_ctx = 0
        n_cut = n_events = n_kept = 0
        for r0, r1, c0, c1 in context_spans(t.keys, B, n_ctx):
            kc = t.keys[r0:r1]
            ev = nonevent[kc % B]
            np.logical_not(ev, out=ev)
            if in_trie[k] is not None:
                ev &= in_trie[k][r0:r1]
            if k > 1:
                ev &= ~skip_ctx[kc // B]
            n_c = c1 - c0
            # SRILM counts every follower in its count trie as observed, a zero count too (a KN count
            # no longer n-gram extends, a prefix a counts file lacks); only above unigrams does it
            # then skip the zeros (a unigram of count 0 keeps its interpolated lower-order share)
            obs = np.bincount(kc[ev] // B - c0, minlength=n_c).astype(np.float64)
            if k > 1:
                ev &= used[r0:r1] > 0
            vi = np.flatnonzero(ev)  # the events of this span: their rows, contexts and counts
            del ev
            vpar = kc[vi]
            vpar //= B
            vpar -= c0  # the span's own context numbers
            vc = used[r0:r1][vi].astype(np.float64)
            total = np.bincount(vpar, weights=vc, minlength=n_c)
            if k == 1 and len(vc) and not total[0] > 0:  # SRILM skips a context of total 0 (zero counts only)
                vi, vpar, vc = vi[:0], vpar[:0], vc[:0]
            if disc.method == "kn" and disc.interpolate:  # only modified KN's lower-order weight counts the contexts' 2s and 3+s
                min2 = np.bincount(vpar[vc >= 2], minlength=n_c).astype(np.float64)
                min3 = np.bincount(vpar[vc >= 3], minlength=n_c).astype(np.float64)
            else:
                min2 = min3 = None
            if disc.gtmin > 1:  # below the cutoff d = 0: not in the model, only in the totals above (the same result, less work)
                above = (vc >= disc.gtmin) | (vc <= 0)  # SRILM's d(0) = 1 comes before the cutoff
                n_cut += len(vi) - int(np.count_nonzero(above))
                vi, vpar, vc = vi[above], vpar[above], vc[above]
                del above
            if disc.interpolate:
                if k == 1:
                    lower = np.full(len(vi), float(lp2p(uniform_lp)))
                else:
                    lower = lp2p(bo_lookup(tabs, B, tables[k - 1].suffix[vpar + c0], k - 2, kc[vi] % B))
            else:
                lower = None
            del kc
            extra = None  # the retries' denominator increments per context (none until a retry)
            interp_ctx = np.full(n_c, disc.interpolate, dtype=bool)
            warned: dict[int, list[str]] = {}
            while True:
                tot = total if extra is None else total + extra
                with np.errstate(divide="ignore", invalid="ignore"):
                    tv = tot[vpar]
                    d = disc.discount(vc, tv, obs[vpar])
                    p = (d * vc) / tv
                    del tv
                    if lower is not None:
                        lam = disc.lower_weight(tot, obs, min2, min3)
                        p = np.where(interp_ctx[vpar], p + lam[vpar] * lower, p)
                        del lam
                kept = d != 0
                tp = np.bincount(vpar[kept], weights=p[kept], minlength=n_c)
                if disc.nodiscount:
                    break
                retry = (total > 0) & (tp > 1.0 - PROB_EPSILON) & (obs < V)
                if not retry.any():
                    break
                for ci in np.flatnonzero(retry):
                    what = "disabling interpolation" if interp_ctx[ci] else "incrementing denominator"
                    warned.setdefault(int(ci), []).append(f"warning: {1.0 - tp[ci]:g} backoff probability mass left for "
                                                          f"\"{context_text(voc, tabs, k - 1, int(ci) + c0, B)}\" -- {what}")
                extra = np.zeros(n_c) if extra is None else extra
                extra = np.where(retry & ~interp_ctx, extra + 1, extra)
                interp_ctx = np.where(retry, False, interp_ctx)
            for ci in sorted(warned):  # SRILM retries one context at a time (the spans come in context order)
                logbuf.extend(warned[ci])
            ki = vi[kept]
            ki += r0
            tabs[k].logp[ki] = p2lp(p[kept])
            tabs[k].has[ki] = True
            n_kept += len(ki)
            n_events += len(vi)
            del ki, p, d, tp, tot, lower, total, obs, min2, min3, extra, interp_ctx, vpar, vc, vi, kept
        del used
        if k > 1:
            del skip_ctx
        if k == 1:  # non-event unigrams get log 0 (SRILM), except <unk>, dropped from a closed model
            w = t.words
            ne = nonevent[w] & (w != unk_id)
            if in_trie[1] is not None:  # the words of the count trie (None: every one)
                ne &= in_trie[1]
            ne[w == bos] = True  # SRILM's estimate makes the <s> unigram even where nothing counted it (-read)
            ne = np.flatnonzero(ne)
            tabs[1].logp[ne] = NEG_INF32
            tabs[1].has[ne] = True
        if n_disc_ctx:
            logbuf.append(f"discarded {n_disc_ctx} {k}-gram contexts containing pseudo-events")
        n_zero = n_cut + n_events - n_kept
        if n_zero:
            logbuf.append(f"discarded {n_zero} {k}-gram probs discounted to zero")
        if k == 1:  # SRILM's computeBOWs(k - 1)
            distribute_unigram_mass(tabs[1], ~nonevent, logbuf, sequential_sum=True)
        else:
            compute_bows(k - 1, tabs, voc, logbuf)
        if k < N and not unk:  # the next order's contexts that hold <unk>
            cu.append(np.empty(len(t), bool))
            for r0 in range(0, len(t), SPAN_ROWS):
                kc = t.keys[r0:r0 + SPAN_ROWS]
                cu[k][r0:r0 + SPAN_ROWS] = (cu[k - 1][kc // B] if k > 1 else False) | (kc % B == unk_id)
            cu[k - 1] = None
        if k > 1:
            release(k - 1)
        del t
    release(N)

    # ---- fixup: every context node gets a probability (its backoff estimate)
    inserted: dict[int, int] = {}
    for k in range(N - 1, 0, -1):
        tk, hi = tabs[k], tabs[k + 1]
        tk.node[hi.keys[hi.has] // B] = True
        tk.node[hi.suffix[hi.node]] = True
        missing = np.flatnonzero(tk.node & ~tk.has)
        if len(missing):
            key = tables[k].keys[missing]
            vals = bo_lookup(tabs, B, key // B, k - 1, key % B)
            tk.logp[missing] = vals
            tk.has[missing] = True
            inserted[k] = len(missing)
    for k in sorted(inserted):
        logbuf.append(f"inserted {inserted[k]} redundant {k}-gram probs")
    # ---- compact: keep the n-grams in the model and the context nodes
    model_tables = compact_tables(tabs, B)
    del tabs, tables  # the full-size tables go before the model builds its scoring caches
    return NgramLM(voc, N, model_tables, unk=unk, estimation_log=logbuf, discounts=discounts)
