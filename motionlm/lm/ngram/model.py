"""The backoff n-gram model: SRILM-exact estimation (NgramLM.cc estimate2/computeBOW/fixupProbs),
float32 lookup (wordProbBO) and the Scorer protocol.

Storage: per order k a sorted key array (``parent_row * B + word``, order 1 dense: row == word id),
float32 log10 probabilities (``-inf`` = log 0, written ``-99``), float32 backoff weights, and flags
(``has_prob``: the n-gram is in the model; ``node``: it is a context node in SRILM's trie, so the
ARPA file carries its bow). All arithmetic that SRILM does in float32 (``LogP``) is done in float32
here, in the same order; probabilities are double (``Prob``). See shared/docs/srilm-compat.md.

The routines every model maker shares live here, once: the table layout (:func:`ngram_tables`,
:meth:`NgramLM.from_ngrams`: the ARPA reader and the static mixture; :func:`compact_tables`),
wordProbBO (:func:`bo_lookup`) and SRILM's backoff weights (:func:`bow_terms` = computeBOW,
:func:`compute_bows` = computeBOWs(k), :func:`distribute_unigram_mass` = computeBOWs(0) with
distributeProb, :func:`recompute_bows` = recomputeBOWs), used by estimation, ``mix.py`` and ``prune.py``.
"""

from __future__ import annotations

import math
from itertools import chain
from collections.abc import Hashable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from motionlm.errors import ConfigError, EstimationError
from motionlm.lm.ngram.counts import (
    MAX_ORDER, PAUSE, NgramCounts, count_sentences, kn_modified_counts, ngram_ids,
)
from motionlm.lm.ngram.discount import (
    DEFAULT_ADDSMOOTH, DEFAULT_CDISCOUNT, DEFAULT_GTMAX, DEFAULT_GTMIN, METHODS, PROB_EPSILON, Discount,
    estimate_discount,
)
from motionlm.lm.ngram.index import KeyIndex
from motionlm.lm.scoring import BOS, EOS, Vocabulary

LN10 = math.log(10.0)
F32 = np.float32
NEG_INF32 = np.float32(-np.inf)


def lp2p(logp) -> np.ndarray:
    """SRILM's LogPtoProb: exp(logp * M_LN10) in double, from a float32 log10 value."""
    return np.exp(np.asarray(logp, dtype=np.float64) * LN10)


def p2lp(p) -> np.ndarray:
    """SRILM's ProbToLogP: float32(log10(p)) (log10 0 = -inf)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.log10(np.asarray(p, dtype=np.float64)).astype(F32)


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


class NgramLM:
    """A backoff n-gram model with SRILM's semantics; implements motionlm.lm.scoring.Scorer.

    Build with :func:`estimate`, :meth:`read_arpa` or :meth:`from_ngrams`. ``order`` is the order it scores with.
    States are tuples of token ids: the longest suffix of the history that still matters.
    """

    def __init__(self, vocab: Vocabulary, order: int, keys, logp, has_prob, bow, node, suffix,
                 *, unk: bool, estimation_log: Sequence[str] = (), discounts: Sequence[Discount] = (),
                 file_counts: Mapping[int, int] | None = None) -> None:
        self.vocab = vocab
        self.order = int(order)
        self.base = len(vocab)
        self._keys = keys
        self._logp = logp
        self._has = has_prob
        self._bow = bow
        self._node = node
        self._suffix = suffix
        self.open_vocabulary = bool(unk)
        self.estimation_log = tuple(estimation_log)
        self.discounts = tuple(discounts)
        self._finish()
        self.file_counts = dict(file_counts) if file_counts is not None else self.ngram_counts()

    @classmethod
    def from_ngrams(cls, vocab: Vocabulary, order: int, explicit: Mapping, nodes: Mapping | None = None, *,
                    unk: bool, renormalize: np.ndarray | None = None, log: list | None = None,
                    file_counts: Mapping[int, int] | None = None) -> "NgramLM":
        """The model of explicit n-grams: ``explicit[k] = (ids (n, k) int64, float32 log10 p, float32
        bow with NaN where the n-gram carries none, or None)`` for k = 1..order, distinct n-grams in
        ``vocab`` ids; ``nodes[k]``: ids of further context nodes (see :func:`ngram_tables`).

        unk: open vocabulary. renormalize: an event-word mask; when given, every backoff weight is
        recomputed first, as SRILM's recomputeBOWs does after a static mixture (:func:`recompute_bows`:
        distributeProb over those words, then computeBOW for every context node), its warnings
        going to ``log`` (kept as ``estimation_log``). file_counts: the ARPA header's counts, when
        read from a file."""
        tables = ngram_tables(len(vocab), order, explicit, nodes)
        logbuf = log if log is not None else []
        if renormalize is not None:
            keys, logp, has, bow, node, suffix = tables
            recompute_bows(vocab, order, keys, suffix, logp, has, bow, node, renormalize, logbuf)
        return cls(vocab, order, *tables, unk=unk, estimation_log=logbuf, file_counts=file_counts)

    # ---------------------------------------------------------------- internals
    def _finish(self) -> None:
        n = self.order
        B = self.base
        self._words = [None] + [self._keys[k] % B for k in range(1, n + 1)]
        self._fstart = [None] * (n + 1)
        self._fend = [None] * (n + 1)
        self._rel = [None] * (n + 1)
        for k in range(0, n):
            rows = np.arange(len(self._keys[k]) if k > 0 else 1, dtype=np.int64)
            nxt = self._keys[k + 1]
            self._fstart[k] = np.searchsorted(nxt, rows * B)
            self._fend[k] = np.searchsorted(nxt, (rows + 1) * B)
            if k > 0:
                hasf = np.zeros(len(rows), dtype=bool)
                hasf[nxt[self._has[k + 1]] // B] = True
                self._rel[k] = hasf | (self._bow[k] != 0)
        self._uni = np.where(self._has[1], self._logp[1], NEG_INF32).astype(F32)
        self._unk = self.vocab.unk_id
        if not self.open_vocabulary:
            self._uni[self._unk] = NEG_INF32  # closed vocabulary: <unk> is a non-event
        self._row_cache: dict[tuple, int] = {(): 0}
        self._fast: list[tuple | None] = [None] * (n + 1)
        self._lp_cache: dict[tuple, np.ndarray] = {}

    def _row(self, ids: tuple) -> int:
        """Row of the n-gram ``ids`` in its order's table, -1 where absent (cached)."""
        r = self._row_cache.get(ids)
        if r is not None:
            return r
        k = len(ids)
        if k > self.order:
            return -1
        if k == 1:
            r = int(ids[0])
        else:
            p = self._row(ids[:-1])
            if p < 0:
                r = -1
            else:
                key = p * self.base + int(ids[-1])
                keys = self._keys[k]
                i = int(np.searchsorted(keys, key))
                r = i if i < len(keys) and keys[i] == key else -1
        if len(self._row_cache) > 2_000_000:
            self._row_cache = {(): 0}
        self._row_cache[ids] = r
        return r

    # ---------------------------------------------------------------- Scorer protocol
    def initial_state(self) -> Hashable:
        return self.advance((), self.vocab.bos_id)

    def advance(self, state: Hashable, token: int) -> Hashable:
        if token == self._unk and not self.open_vocabulary:
            return ()  # SRILM cuts the history at an OOV
        h = tuple(state) + (int(token),)
        m = min(len(h), self.order - 1)
        for j in range(m, 0, -1):
            cand = h[-j:]
            r = self._row(cand)
            if r >= 0 and self._rel[j][r]:
                return cand
        return ()

    def _row_logprobs(self, state: tuple) -> np.ndarray:
        lp = self._uni.copy()
        acc = np.zeros(self.base, dtype=F32)
        B = self.base
        for j in range(1, len(state) + 1):
            r = self._row(state[-j:])
            if r < 0:
                break
            acc += self._bow[j][r]
            s, e = self._fstart[j][r], self._fend[j][r]
            if e > s:
                sel = self._has[j + 1][s:e]
                ws = (self._keys[j + 1][s:e] % B)[sel]
                lp[ws] = self._logp[j + 1][s:e][sel]
                acc[ws] = 0
        out = (lp + acc).astype(np.float64)
        out[self.vocab.bos_id] = -np.inf
        if not self.open_vocabulary:
            out[self._unk] = -np.inf
        return out

    def logprobs(self, states: Sequence[Hashable]) -> np.ndarray:
        """(B, V) log10 P(token | state) for every token id, in SRILM's float32 arithmetic.

        Rows are computed for the whole batch at once (vectorised over states and levels) and
        cached per state, so a planner re-expanding a state pays nothing."""
        n = len(states)
        out = np.empty((n, self.base), dtype=np.float64)
        cache = self._lp_cache
        todo: list[int] = []
        keys: list[tuple] = []
        keep = self.order - 1
        for i, st in enumerate(states):
            st = tuple(st)[-keep:] if keep else ()
            row = cache.get(st)
            if row is None:
                todo.append(i)
                keys.append(st)
            else:
                out[i] = row
        if todo:
            uniq = list(dict.fromkeys(keys))
            rows = self._rows_batch(uniq)  # float32 (len(uniq), V)
            if len(uniq) == len(todo) == n:
                out[...] = rows
            else:
                pos = {st: k for k, st in enumerate(uniq)}
                out[todo] = rows[[pos[st] for st in keys]]
            limit = max(1024, 100_000_000 // (4 * self.base))
            if len(cache) + len(uniq) > limit:
                cache.clear()
            for k, st in enumerate(uniq):
                cache[st] = rows[k]
        return out

    def _rows_batch(self, states: list[tuple]) -> np.ndarray:
        """float32 rows for distinct states: p(w | longest context with an explicit p) plus the
        float32 sum of the deeper backoff weights, accumulated in SRILM's order."""
        n, B = len(states), self.base
        maxlen = max((len(s) for s in states), default=0)
        bows = np.zeros((n, maxlen + 1), dtype=F32)
        levels = []
        for j in range(1, maxlen + 1):
            sel = [(i, self._row(s[-j:])) for i, s in enumerate(states) if len(s) >= j]
            sel = [(i, r) for i, r in sel if r >= 0]
            idx = np.fromiter((i for i, _ in sel), dtype=np.int64, count=len(sel))
            r = np.fromiter((r for _, r in sel), dtype=np.int64, count=len(sel))
            bows[idx, j] = self._bow[j][r]
            levels.append((j, idx, r))
        # tail[:, k] = bow_{k+1} + bow_{k+2} + ... (float32, left to right, as wordProbBO adds them)
        tail = np.zeros((n, maxlen + 1), dtype=F32)
        for k in range(maxlen + 1):
            acc = np.zeros(n, dtype=F32)
            for j in range(k + 1, maxlen + 1):
                acc = (acc + bows[:, j]).astype(F32)
            tail[:, k] = acc
        res = self._uni[None, :] + tail[:, 0][:, None]
        for j, idx, r in levels:
            s0, e0 = self._fstart[j][r], self._fend[j][r]
            cnt = e0 - s0
            tot = int(cnt.sum())
            if tot == 0:
                continue
            rep = np.repeat(idx, cnt)
            fol = np.repeat(s0 - np.cumsum(cnt) + cnt, cnt) + np.arange(tot)
            keep = self._has[j + 1][fol]
            rep, fol = rep[keep], fol[keep]
            ws = self._keys[j + 1][fol] % B
            res[rep, ws] = (self._logp[j + 1][fol] + tail[rep, j]).astype(F32)
        res[:, self.vocab.bos_id] = NEG_INF32
        if not self.open_vocabulary:
            res[:, self._unk] = NEG_INF32
        return res

    def sentence_log10_probs(self, sentences: Sequence[Sequence[int]]) -> list[np.ndarray]:
        """Vectorised scoring: for each sentence of token ids (``</s>`` last, no ``<s>``), the
        log10 probability of every token given ``<s>`` and the tokens before it, exactly as
        ``logprobs``/``advance`` give them (the history cut at a closed-vocabulary OOV)."""
        if not len(sentences):
            return []
        lengths = np.fromiter(map(len, sentences), dtype=np.int64, count=len(sentences))
        flat = np.fromiter(chain.from_iterable(sentences), dtype=np.int64, count=int(lengths.sum()))
        return np.split(self.flat_log10_probs(flat, lengths), np.cumsum(lengths)[:-1])

    def flat_log10_probs(self, flat: np.ndarray, lengths: np.ndarray) -> np.ndarray:
        """:meth:`sentence_log10_probs` on the concatenated token ids of all sentences (each
        ending in ``</s>``) and their lengths; ``motionlm.lm.scoring.perplexity`` uses it.

        Every n-gram of the text (``<s>`` prepended to each sentence) is looked up once per order
        in a hash index over that order's keys (built on first use, see ``index.py``): the
        k-gram ending at a position is both the k-gram hit of its own token and the context of
        the next one. The float32 arithmetic is wordProbBO's, level by level, as in ``lookup``."""
        flat = np.asarray(flat, dtype=np.int64)
        lengths = np.asarray(lengths, dtype=np.int64)
        if len(flat) == 0:
            return np.zeros(0)
        B, N = self.base, self.order
        ends = np.cumsum(lengths + 1)
        starts = ends - lengths - 1
        n = int(ends[-1])
        seq = np.empty(n, dtype=np.int64)  # <s> w1 .. </s> <s> w1 .. </s> ...
        is_tgt = np.ones(n, dtype=bool)
        is_tgt[starts] = False
        seq[starts] = self.vocab.bos_id
        seq[is_tgt] = flat
        tgt = seq[1:]  # the token at positions 1..n-1 (position 0 is a <s>, never a target)
        lp = self._uni.take(tgt)
        acc = np.zeros(n - 1, dtype=F32)
        if N > 1:
            # History cuts: no n-gram of the history may reach back over a sentence start or (closed
            # vocabulary) over an OOV, where SRILM cuts the history. ctx[p-1] is the row of the
            # j-gram ending at p-1 (-1: not in the model or not usable); a needle built with a
            # negative target matches no key, so no usable n-gram ends at a cut.
            cut = ~is_tgt[1:]
            ctx = seq[:-1].copy()
            if not self.open_vocabulary:
                oov = tgt == self._unk
                cut |= oov
                ctx[1:][oov[:-1]] = -1
            tgt_q = np.where(cut, -(1 << 62), tgt)
        for j in range(1, N):
            index, lp_or_nan, bow_pad = self._fast_tables(j + 1)
            np.add(acc, self._fast_tables(j)[2].take(ctx), out=acc)  # row -1 reads -0.0: x + -0.0 == x
            g = index.rows(ctx * B + tgt_q)  # ctx = -1 gives a negative needle: no match
            val = lp_or_nan.take(g)  # NaN: no probability (row -1 reads the NaN pad)
            # on a hit: lp = val, acc = +0.0; selected bit by bit (hits are unpredictable, and a
            # branch per element costs more than the whole rest of the level)
            keep = (val == val).view(np.int8).astype(np.int32)
            keep -= 1  # 0 on a hit, all bits set elsewhere
            vbits = val.view(np.int32)
            sel = np.bitwise_xor(vbits, lp.view(np.int32))
            sel &= keep
            sel ^= vbits
            lp = sel.view(F32)
            acc.view(np.int32)[...] &= keep
            if j + 1 < N:
                ctx = np.empty(n - 1, dtype=np.int64)
                ctx[0] = -1
                ctx[1:] = g[:-1]
        out = np.empty(n, dtype=np.float64)
        out[1:] = lp + acc
        out = out[is_tgt]
        out[flat == self.vocab.bos_id] = -np.inf
        if not self.open_vocabulary:
            out[flat == self._unk] = -np.inf
        return out

    def _fast_tables(self, k: int) -> tuple[KeyIndex | None, np.ndarray | None, np.ndarray]:
        """Order k's scoring tables, built once per model on first use: the hash index of its keys
        (k >= 2), its log10 probabilities with NaN where an n-gram has none, and its bows, each
        padded with one trailing entry (NaN, -0.0) that row -1 reads. (A model never holds a NaN
        probability: the ARPA reader rejects one and estimation cannot produce one.)"""
        t = self._fast[k]
        if t is None:
            bow_pad = np.append(self._bow[k], F32(-0.0)).astype(F32) if k < self.order else np.zeros(1, F32)
            if k == 1:
                t = (None, None, bow_pad)
            else:
                lp = np.where(self._has[k], self._logp[k], F32(np.nan)).astype(F32)
                t = (KeyIndex(self._keys[k]), np.append(lp, F32(np.nan)).astype(F32), bow_pad)
            self._fast[k] = t
        return t

    def lookup(self, context: Sequence[int], word: int) -> tuple[float, int]:
        """(log10 P(word | context), length of the n-gram used): SRILM's wordProbBO and the
        ``[Ngram]`` of ``ngram -debug 2`` (0 where the word has no probability). ``context``: ids,
        most recent last; only its last order-1 ids are used."""
        ctx = tuple(int(c) for c in context)[-(self.order - 1):] if self.order > 1 else ()
        word = int(word)
        if word == self._unk and not self.open_vocabulary:
            return float("-inf"), 0
        if self._has[1][word]:
            logp, found = self._logp[1][word], 1
        else:
            logp, found = NEG_INF32, 0
        bow = F32(0)
        for j in range(1, len(ctx) + 1):
            r = self._row(ctx[-j:])
            if r < 0:
                break
            bow = F32(bow + self._bow[j][r])
            i = self._row(ctx[-j:] + (word,))
            if i >= 0 and self._has[j + 1][i]:
                logp, bow, found = self._logp[j + 1][i], F32(0), j + 1
        return float(F32(logp + bow)), found

    def __repr__(self) -> str:
        counts = ", ".join(f"{k}:{int(self._has[k].sum())}" for k in range(1, self.order + 1))
        return f"NgramLM(order={self.order}, vocab={len(self.vocab)}, ngrams={{{counts}}})"

    def ngram_counts(self) -> dict[int, int]:
        """Number of n-grams of every order in the model (the ARPA header)."""
        return {k: int(self._has[k].sum()) for k in range(1, self.order + 1)}

    def ngrams(self, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(ids (n, k), log10 p float32, bow float32 with NaN where the n-gram carries none) of order k."""
        rows = np.flatnonzero(self._has[k])
        ids = ngram_ids(self._keys, k, rows, self.base)
        bow = self._bow[k][rows].astype(F32)
        if k < self.order:
            bow = np.where(self._node[k][rows], bow, F32(np.nan))
        else:
            bow = np.full(len(rows), np.nan, dtype=F32)
        return ids, self._logp[k][rows], bow

    # ---------------------------------------------------------------- I/O
    @classmethod
    def read_arpa(cls, path, order: int | None = None, *, unk: bool | None = None) -> "NgramLM":
        """Read an ARPA file written by SRILM, KenLM or :meth:`write_arpa`. With ``order``, n-grams
        above it are skipped (as ``ngram -order``). ``unk``: open vocabulary (as ``ngram -unk``);
        None: open when the file gives <unk> a probability. Raises ArpaFormatError naming file:line."""
        from motionlm.lm.ngram.arpa import read_arpa

        return read_arpa(path, order=order, unk=unk)

    def write_arpa(self, path) -> None:
        """Write SRILM's ARPA layout atomically (byte-identical for equal models)."""
        from motionlm.lm.ngram.arpa import write_arpa

        write_arpa(self, path)


# ==================================================================== the tables: lookups and building
def find_keys(keys: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(positions clipped to the array, found mask) of the needles ``q`` in the sorted ``keys``
    (needles are sorted first: numpy's binary search is several times faster on sorted needles)."""
    if len(keys) == 0:
        return np.zeros(len(q), dtype=np.int64), np.zeros(len(q), dtype=bool)
    if len(q) > 256:
        order = np.argsort(q)
        pos = np.empty(len(q), dtype=np.int64)
        pos[order] = np.searchsorted(keys, q[order])
    else:
        pos = np.searchsorted(keys, q)
    np.minimum(pos, len(keys) - 1, out=pos)
    return pos, keys[pos] == q


def rows_of(keys, ids: np.ndarray, base: int) -> np.ndarray:
    """Rows of the n-grams ``ids`` ((n, k) word ids, oldest first), all known to be in the tables
    (which are closed under prefixes), in their order's key table ``keys[k]``. Unsorted needles are
    sorted first (several times faster, as in :func:`find_keys`)."""
    r = ids[:, 0].astype(np.int64)
    for j in range(1, ids.shape[1]):
        q = r * base + ids[:, j]
        if len(q) > 256 and not (q[1:] >= q[:-1]).all():
            o = np.argsort(q)
            r = np.empty(len(q), dtype=np.int64)
            r[o] = np.searchsorted(keys[j + 1], q[o])
        else:
            r = np.searchsorted(keys[j + 1], q)
    return r


def bo_lookup(keys, suffix, logp, has, bow, base: int, ctx_rows: np.ndarray, L: int, words: np.ndarray) -> np.ndarray:
    """SRILM's wordProbBO(word | context), vectorised, for contexts given as rows of order L (L = 0:
    no context), float32: the probability of the longest suffix with an explicit p, plus the
    weights of the longer context nodes, accumulated in SRILM's order."""
    words = np.asarray(words, dtype=np.int64)
    lp = np.where(has[1][words], logp[1][words], NEG_INF32).astype(F32)
    acc = np.zeros(len(words), dtype=F32)
    if L == 0 or len(words) == 0:
        return (lp + acc).astype(F32)
    chain = [None] * (L + 1)
    chain[L] = np.asarray(ctx_rows, dtype=np.int64)
    for j in range(L, 1, -1):
        chain[j - 1] = suffix[j][chain[j]]
    for j in range(1, L + 1):
        r = chain[j]
        acc = (acc + bow[j][r]).astype(F32)
        pos_c, ok = find_keys(keys[j + 1], r * base + words)
        ok &= has[j + 1][pos_c]
        lp = np.where(ok, logp[j + 1][pos_c], lp)
        acc = np.where(ok, F32(0), acc).astype(F32)
    return (lp + acc).astype(F32)


def row_sort_keys(a: np.ndarray, base: int) -> list[np.ndarray]:
    """Integer sort keys of the rows of ``a`` (ids < base): columns packed base ``base``, as many
    per int64 as fit, most significant first."""
    k = a.shape[1]
    per = 1
    while per < k and base ** (per + 1) < 2 ** 62:
        per += 1
    out = []
    for s in range(0, k, per):
        key = a[:, s].astype(np.int64)
        for c in range(s + 1, min(s + per, k)):
            key = key * base + a[:, c]
        out.append(key)
    return out


def lex_order(keys: list[np.ndarray]) -> np.ndarray:
    """The stable permutation sorting rows by ``keys`` (most significant first)."""
    return np.argsort(keys[0], kind="stable") if len(keys) == 1 else np.lexsort(keys[::-1])


def unique_rows(a: np.ndarray, base: int) -> np.ndarray:
    """``np.unique(a, axis=0)`` (the distinct rows, lexicographically sorted) for ids < base, 2-3x faster."""
    if len(a) < 2:
        return a.copy()
    keys = row_sort_keys(a, base)
    o = lex_order(keys)
    new = np.zeros(len(a), bool)
    new[0] = True
    for key in keys:
        ks = key[o]
        new[1:] |= ks[1:] != ks[:-1]
    return a[o[new]]


def ngram_tables(base: int, order: int, explicit: Mapping, nodes: Mapping | None = None):
    """The model arrays ``(keys, logp, has, bow, node, suffix)`` (see the module doc) of the
    explicit n-grams ``explicit[k] = (ids (n, k), float32 log10 p, float32 bow with NaN where an
    n-gram carries none, or None: no bows)`` for k = 1..order (a missing order has none), the n-grams
    distinct; ``nodes[k]``: ids (n, k) of further context nodes (k < order).

    Rows: every word (order 1), then per order the explicit n-grams and nodes closed under prefixes
    and suffixes (the table layout). Context nodes (SRILM's trie nodes, whose bows the ARPA file
    carries): the given ones, the n-grams with a bow (below the top order), the contexts of explicit
    n-grams, closed under suffixes (the trie path); the top order has none."""
    B = base
    empty = (np.zeros((0, 0), np.int64), np.zeros(0, F32), None)
    expl = [None] + [explicit.get(k, empty) for k in range(1, order + 1)]
    extra = {k: v for k, v in (nodes or {}).items() if 1 <= k < order and len(v)}
    # ---- closed (prefix and suffix) row sets per order, each in key (= lexicographic id) order
    sets: list = [None] * (order + 2)
    sets[order + 1] = np.zeros((0, order + 1), dtype=np.int64)
    for k in range(order, 1, -1):
        hi = sets[k + 1]
        parts = [expl[k][0].reshape(-1, k), hi[:, :-1], hi[:, 1:]]
        if k in extra:
            parts.append(extra[k])
        sets[k] = unique_rows(np.concatenate(parts, axis=0), B)
    keys = [np.zeros(1, np.int64), np.arange(B, dtype=np.int64)]
    suffix = [np.zeros(1, np.int64), np.zeros(B, np.int64)]
    for k in range(2, order + 1):
        ids = sets[k]  # lexicographic order: the parents' rows ascend, so the keys come out sorted
        keys.append(rows_of(keys, ids[:, :-1], B) * B + ids[:, -1])
        suffix.append(rows_of(keys, ids[:, 1:], B))
    # ---- values and node flags
    logp, has, bow, node = [np.zeros(1, F32)], [np.ones(1, bool)], [np.zeros(1, F32)], [np.ones(1, bool)]
    for k in range(1, order + 1):
        n = len(keys[k])
        lpk = np.full(n, NEG_INF32, dtype=F32)
        hk = np.zeros(n, dtype=bool)
        bk = np.zeros(n, dtype=F32)
        nd = np.zeros(n, dtype=bool)
        ids, lp, bw = expl[k]
        if len(ids):
            r = rows_of(keys, ids, B)
            lpk[r] = lp
            hk[r] = True
            if bw is not None and k < order:
                okb = ~np.isnan(bw)
                bk[r[okb]] = bw[okb]
                nd[r[okb]] = True
        if k in extra:
            nd[rows_of(keys, extra[k], B)] = True
        logp.append(lpk)
        has.append(hk)
        bow.append(bk)
        node.append(nd)
    for k in range(order - 1, 0, -1):
        nd = node[k]
        nd[keys[k + 1][has[k + 1]] // B] = True
        nd[suffix[k + 1][node[k + 1]]] = True
    return keys, logp, has, bow, node, suffix


def compact_tables(keys, logp, has, bow, node, suffix, base: int, order: int):
    """Drop the rows (above order 1) that are neither n-grams of the model nor context nodes,
    renumbering the rows that stay."""
    B = base
    nk, nl, nh, nb, nn, ns = [keys[0]], [logp[0]], [has[0]], [bow[0]], [node[0]], [suffix[0]]
    remap_prev = np.zeros(1, dtype=np.int64)
    for k in range(1, order + 1):
        keep = np.ones(len(keys[1]), dtype=bool) if k == 1 else has[k] | node[k]
        remap = np.full(len(keys[k]), -1, dtype=np.int64)
        remap[keep] = np.arange(int(keep.sum()), dtype=np.int64)
        if k == 1:
            nk.append(keys[1])
            ns.append(np.zeros(len(keys[1]), np.int64))
        else:
            kk = keys[k][keep]
            nk.append(remap_prev[kk // B] * B + kk % B)
            sfx = suffix[k][keep]
            ns.append(np.where(sfx >= 0, remap_prev[np.maximum(sfx, 0)], -1))
        nl.append(logp[k][keep])
        nh.append(has[k][keep])
        nb.append(bow[k][keep])
        nn.append(node[k][keep])
        remap_prev = remap
    return nk, nl, nh, nb, nn, ns


# ==================================================================== SRILM's computeBOW(s), distributeProb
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


def context_text(vocab: Vocabulary, keys, k: int, row: int, base: int) -> str:
    """The order-k context at ``row`` as SRILM prints it: most recent word first."""
    ids = ngram_ids(keys, k, [row], base)[0]
    return " ".join(vocab.token(int(t)) for t in ids[::-1])


def bow_terms(k: int, keys, suffix, logp, has, bow, vocab: Vocabulary, log: list, contexts=None):
    """SRILM's computeBOW for the order-k contexts (k >= 1; ``contexts``: a mask over the order-k
    rows, None = all of them), vectorised: per row, the numerator ``1 - sum p(w|h)`` and denominator
    ``1 - sum p_BO(w|h')`` over the explicit words w of context h (h' = h without its oldest word),
    each clipped to 0 within Prob_Epsilon of it.

    - denominator < Prob_Epsilon with a numerator > Prob_Epsilon: the backoff distribution has no
      mass left, so the context's probabilities are rescaled (in ``logp``, in place) to sum to 1;
      numerator and denominator become 0 (bow 0);
    - else a negative numerator: ``fail`` (an improper context; computeBOWs gives it bow -99);
    - else a denominator <= 0: numerator and denominator 0 (bow 0). (SRILM's "denominator <= 0 with
      a numerator > Prob_Epsilon" failure cannot happen after the rescaling case.)

    Warnings go to ``log`` as SRILM prints them: the negative numerators, then the rescaled contexts,
    each in row order. Returns ``(num, den, fail, rows, par, words, lower)``: per order-k row the
    numerator, denominator and failure flag; per explicit (k+1)-gram its row, context row, word and
    float32 backoff probability p_BO(w|h')."""
    B = len(vocab)
    hi = k + 1
    n_ctx = len(keys[k])
    rows = np.flatnonzero(has[hi])
    key = keys[hi][rows]
    par = key // B
    w = key % B
    lower = bo_lookup(keys, suffix, logp, has, bow, B, suffix[k][par], k - 1, w)
    num = 1.0 - np.bincount(par, weights=lp2p(logp[hi][rows]), minlength=n_ctx)
    den = 1.0 - np.bincount(par, weights=lp2p(lower), minlength=n_ctx)
    num = np.where(np.abs(num) < PROB_EPSILON, 0.0, num)
    den = np.where(np.abs(den) < PROB_EPSILON, 0.0, den)
    ctx = np.ones(n_ctx, dtype=bool) if contexts is None else contexts
    rescale = ctx & (den < PROB_EPSILON) & (num > PROB_EPSILON)
    fail = ctx & ~rescale & (num < 0)
    zero = ctx & ~rescale & ~fail & (den <= 0)
    for ci in np.flatnonzero(fail):
        log.append(f"BOW numerator for context \"{context_text(vocab, keys, k, int(ci), B)}\" is {num[ci]:g} < 0")
    if rescale.any():
        scale = np.zeros(n_ctx, dtype=F32)
        scale[rescale] = -p2lp(1.0 - num[rescale])
        sel = rescale[par]
        logp[hi][rows[sel]] = (logp[hi][rows[sel]] + scale[par[sel]]).astype(F32)
        for ci in np.flatnonzero(rescale):
            log.append(f"BOW denominator for context \"{context_text(vocab, keys, k, int(ci), B)}\" is zero; "
                       "scaling probabilities to sum to 1")
    num = np.where(rescale | zero, 0.0, num)
    den = np.where(rescale | zero, 0.0, den)
    return num, den, fail, rows, par, w, lower


def compute_bows(k: int, keys, suffix, logp, has, bow, vocab: Vocabulary, log: list, contexts=None) -> None:
    """SRILM's computeBOWs(k) for k >= 1: :func:`bow_terms`, then ``bow[k]`` (in place) =
    log10 numerator - log10 denominator, 0 where both are below Prob_Epsilon, -inf (-99) for a failed
    context; 0 for the rows outside ``contexts``."""
    num, den, fail, *_ = bow_terms(k, keys, suffix, logp, has, bow, vocab, log, contexts)
    with np.errstate(divide="ignore", invalid="ignore"):
        b = (np.log10(num) - np.log10(den)).astype(F32)
    b[(num < PROB_EPSILON) & (den < PROB_EPSILON)] = 0
    b[fail] = NEG_INF32
    if contexts is not None:
        b[~contexts] = 0
    bow[k][...] = b


def distribute_unigram_mass(logp, has, events, log: list, *, sequential_sum: bool = False) -> None:
    """SRILM's computeBOWs(0): the unigrams' leftover mass ``1 - sum p(w)`` (0 within Prob_Epsilon)
    is distributeProb'ed, in place (``logp``/``has``: the order-1 arrays): split evenly over the event
    words (``events``) without a probability (zerotons; with no mass they get log 0), or, when there
    are none, added evenly to every event word. A negative mass is only reported.

    sequential_sum: add the probabilities up strictly left to right (estimation does, as for every
    context's numerator) rather than with numpy's pairwise sum (mixing and pruning); the two may
    differ in the last bit of the mass, so each caller keeps its own."""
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


def recompute_bows(vocab: Vocabulary, order: int, keys, suffix, logp, has, bow, node, events, log: list) -> None:
    """SRILM's recomputeBOWs, in place: :func:`distribute_unigram_mass` over ``events``, then
    :func:`compute_bows` for the context nodes of orders 1 .. order-1, shortest first (the longer
    contexts' denominators use the shorter ones' new weights)."""
    distribute_unigram_mass(logp[1], has[1], events, log)
    for k in range(1, order):
        compute_bows(k, keys, suffix, logp, has, bow, vocab, log, node[k])


# ==================================================================== estimation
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
    counts = count_sentences(sents, len(specs), None if vocab is None else [str(w) for w in vocab])
    return _estimate(counts, specs, unk=unk, log=log)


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
    and may not exceed it."""
    n = counts.order if order is None else order
    specs = resolve_specs(n, smoothing, interpolate, cutoffs, gtmax, cdiscount, addsmooth)
    if len(specs) > counts.order:
        raise ConfigError(f"order={n}: the counts hold n-grams up to order {counts.order} only")
    if len(specs) < counts.order:
        counts = NgramCounts(counts.vocab, counts.tables[: len(specs) + 1], counts.oovs)
    if int(counts.tables[1].counts.sum()) == 0:
        raise EstimationError("no n-gram counts: the counts are empty; give a counts file with 'w1 ... wk<TAB>count' lines")
    return _estimate(counts, specs, unk=unk, log=log)


def _estimate(counts: NgramCounts, specs: list[OrderSpec], *, unk: bool, log: list | None) -> NgramLM:
    """SRILM's estimate2 over counted n-grams (see estimate)."""
    N = len(specs)
    logbuf: list[str] = log if log is not None else []
    voc = counts.vocab
    tables = counts.tables
    B = len(voc)
    bos, eos, unk_id = voc.bos_id, voc.eos_id, voc.unk_id
    nonevent = nonevent_mask(voc, unk)
    V = int(B - nonevent.sum())

    # ---- counts used per order (KN-modified below the top order) and the discounts
    used = [None] * (N + 1)
    discounts: list[Discount] = []
    for k in range(1, N + 1):
        sp = specs[k - 1]
        modified = sp.method in ("kn", "ukn") and k < N
        c = kn_modified_counts(tables, k, nonevent, B) if modified else tables[k].counts
        used[k] = c
        ev = ~nonevent[tables[k].words] & (c > 0)
        try:
            d = estimate_discount(sp.method, k, c[ev], gtmin=sp.gtmin, gtmax=sp.gtmax,
                                  interpolate=sp.interpolate, modified=modified, constant=sp.constant, vocab_size=V)
        except EstimationError as e:
            logbuf.extend(getattr(e, "log", ()))
            raise
        logbuf.extend(d.log)
        discounts.append(d)

    # ---- model arrays over the count tables
    keys = [t.keys for t in tables]
    suffix = [t.suffix for t in tables]
    logp = [np.zeros(1, F32)] + [np.full(len(t), NEG_INF32, dtype=F32) for t in tables[1:]]
    has = [np.ones(1, bool)] + [np.zeros(len(t), dtype=bool) for t in tables[1:]]
    bow = [np.zeros(1, F32)] + [np.zeros(len(t), dtype=F32) for t in tables[1:]]
    cu = [np.zeros(1, bool)]
    for k in range(1, N + 1):
        cu.append(cu[k - 1][tables[k].parent] | (tables[k].words == unk_id))
    uniform_lp = F32(-math.log10(V))

    for k in range(1, N + 1):
        t = tables[k]
        disc = discounts[k - 1]
        w, par = t.words, t.parent
        n_ctx = len(tables[k - 1])
        c = used[k].astype(np.float64)
        ev = ~nonevent[w] & (used[k] > 0)
        if k > 1:
            prev = tables[k - 1]
            ctx_last = prev.keys % B
            skip_ctx = (ctx_last == eos) | (cu[k - 1] if not unk else np.zeros(n_ctx, bool))
            n_disc_ctx = int(np.sum(skip_ctx & (prev.counts > 0)))
        else:
            skip_ctx = np.zeros(1, bool)
            n_disc_ctx = 0
        valid = ev & ~skip_ctx[par]
        vi = np.flatnonzero(valid)
        vpar = par[vi]
        vc = c[vi]
        total = np.bincount(vpar, weights=vc, minlength=n_ctx)
        obs = np.bincount(vpar, minlength=n_ctx).astype(np.float64)
        min2 = np.bincount(vpar[vc >= 2], minlength=n_ctx).astype(np.float64)
        min3 = np.bincount(vpar[vc >= 3], minlength=n_ctx).astype(np.float64)
        if disc.interpolate:
            if k == 1:
                lower = np.full(len(vi), float(lp2p(uniform_lp)))
            else:
                lower = lp2p(bo_lookup(keys, suffix, logp, has, bow, B, suffix[k - 1][vpar], k - 2, w[vi]))
        else:
            lower = None
        extra = np.zeros(n_ctx)
        interp_ctx = np.full(n_ctx, disc.interpolate, dtype=bool)
        warned: dict[int, list[str]] = {}
        while True:
            tot = total + extra
            with np.errstate(divide="ignore", invalid="ignore"):
                d = disc.discount(vc, tot[vpar], obs[vpar])
                p = (d * vc) / tot[vpar]
                if lower is not None:
                    lam = disc.lower_weight(tot, obs, min2, min3)
                    p = np.where(interp_ctx[vpar], p + lam[vpar] * lower, p)
            kept = d != 0
            tp = np.bincount(vpar[kept], weights=p[kept], minlength=n_ctx)
            if disc.nodiscount:
                break
            retry = (total > 0) & (tp > 1.0 - PROB_EPSILON) & (obs < V)
            if not retry.any():
                break
            for ci in np.flatnonzero(retry):
                what = "disabling interpolation" if interp_ctx[ci] else "incrementing denominator"
                warned.setdefault(int(ci), []).append(f"warning: {1.0 - tp[ci]:g} backoff probability mass left for "
                                                      f"\"{context_text(voc, keys, k - 1, int(ci), B)}\" -- {what}")
            extra = np.where(retry & ~interp_ctx, extra + 1, extra)
            interp_ctx = np.where(retry, False, interp_ctx)
        for ci in sorted(warned):  # SRILM retries one context at a time
            logbuf.extend(warned[ci])
        ki = vi[kept]
        logp[k][ki] = p2lp(p[kept])
        has[k][ki] = True
        if k == 1:  # non-event unigrams get log 0 (SRILM), except <unk>, dropped from a closed model
            ne = np.flatnonzero(nonevent[w] & (t.counts > 0) & (w != unk_id))
            logp[1][ne] = NEG_INF32
            has[1][ne] = True
        if n_disc_ctx:
            logbuf.append(f"discarded {n_disc_ctx} {k}-gram contexts containing pseudo-events")
        n_zero = int(np.sum(~kept))
        if n_zero:
            logbuf.append(f"discarded {n_zero} {k}-gram probs discounted to zero")
        if k == 1:  # SRILM's computeBOWs(k - 1)
            distribute_unigram_mass(logp[1], has[1], ~nonevent, logbuf, sequential_sum=True)
        else:
            compute_bows(k - 1, keys, suffix, logp, has, bow, voc, logbuf)

    # ---- fixup: every context node gets a probability (its backoff estimate)
    node = [np.ones(1, bool)] + [np.zeros(len(t), dtype=bool) for t in tables[1:]]
    inserted: dict[int, int] = {}
    for k in range(N - 1, 0, -1):
        hk = tables[k + 1].keys
        nd = np.zeros(len(tables[k]), dtype=bool)
        nd[hk[has[k + 1]] // B] = True
        nd[suffix[k + 1][node[k + 1]]] = True
        node[k] = nd
        missing = np.flatnonzero(nd & ~has[k])
        if len(missing):
            vals = bo_lookup(keys, suffix, logp, has, bow, B, tables[k].parent[missing], k - 1, tables[k].words[missing])
            logp[k][missing] = vals
            has[k][missing] = True
            inserted[k] = len(missing)
    for k in sorted(inserted):
        logbuf.append(f"inserted {inserted[k]} redundant {k}-gram probs")
    # ---- compact: keep the n-grams in the model and the context nodes
    keys, logp, has, bow, node, suffix = compact_tables(keys, logp, has, bow, node, suffix, B, N)
    return NgramLM(voc, N, keys, logp, has, bow, node, suffix, unk=unk, estimation_log=logbuf, discounts=discounts)
