"""The backoff n-gram model: SRILM-exact estimation (NgramLM.cc estimate2/computeBOW/fixupProbs),
float32 lookup (wordProbBO) and the Scorer protocol.

Storage: per order k a sorted key array (``parent_row * B + word``, order 1 dense: row == word id),
float32 log10 probabilities (``-inf`` = log 0, written ``-99``), float32 backoff weights, and flags
(``has_prob``: the n-gram is in the model; ``node``: it is a context node in SRILM's trie, so the
ARPA file carries its bow). All arithmetic that SRILM does in float32 (``LogP``) is done in float32
here, in the same order; probabilities are double (``Prob``). See shared/docs/srilm-compat.md.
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
from motionlm.lm.scoring import Vocabulary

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

    Build with :func:`estimate` or :meth:`read_arpa`. ``order`` is the order it scores with.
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


def _find(keys: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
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


# ==================================================================== estimation
def _bo_lookup(keys, suffix, logp, has, bow, base: int, ctx_rows: np.ndarray, L: int, words: np.ndarray) -> np.ndarray:
    """Vectorised wordProbBO(word | context) for contexts given as rows of order L (float32)."""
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
        pos_c, ok = _find(keys[j + 1], r * base + words)
        ok &= has[j + 1][pos_c]
        lp = np.where(ok, logp[j + 1][pos_c], lp)
        acc = np.where(ok, F32(0), acc).astype(F32)
    return (lp + acc).astype(F32)


def _ctx_text(vocab: Vocabulary, ids_oldest_first: np.ndarray) -> str:
    """SRILM prints a context most recent word first."""
    return " ".join(vocab.token(int(t)) for t in ids_oldest_first[::-1])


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

    sentences: list of token lists (no <s>/</s>). smoothing: 'gt' | 'wb' | 'kn' | 'ukn' |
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
    specs = resolve_specs(order, smoothing, interpolate, cutoffs, gtmax, cdiscount, addsmooth)
    if not sents:
        raise EstimationError("no training sentences: every sentence is empty; give at least one non-empty sentence")
    counts = count_sentences(sents, len(specs), None if vocab is None else [str(w) for w in vocab])
    return _estimate(counts, specs, unk=unk, log=log)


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
    nonevent = np.zeros(B, dtype=bool)
    nonevent[bos] = True
    if PAUSE in voc:
        nonevent[voc.id(PAUSE)] = True
    if not unk:
        nonevent[unk_id] = True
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
                lower = lp2p(_bo_lookup(keys, suffix, logp, has, bow, B, suffix[k - 1][vpar], k - 2, w[vi]))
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
                ctx_ids = _ctx_ids(tables, k - 1, int(ci), B)
                what = "disabling interpolation" if interp_ctx[ci] else "incrementing denominator"
                warned.setdefault(int(ci), []).append(f"warning: {1.0 - tp[ci]:g} backoff probability mass left for \"{_ctx_text(voc, ctx_ids)}\" -- {what}")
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
        _compute_bows(k - 1, tables, keys, suffix, logp, has, bow, B, voc, nonevent, V, logbuf)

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
            vals = _bo_lookup(keys, suffix, logp, has, bow, B, tables[k].parent[missing], k - 1, tables[k].words[missing])
            logp[k][missing] = vals
            has[k][missing] = True
            inserted[k] = len(missing)
    for k in sorted(inserted):
        logbuf.append(f"inserted {inserted[k]} redundant {k}-gram probs")
    # ---- compact: keep the n-grams in the model and the context nodes
    keys, logp, has, bow, node, suffix = _compact(keys, logp, has, bow, node, suffix, B, N)
    return NgramLM(voc, N, keys, logp, has, bow, node, suffix, unk=unk, estimation_log=logbuf, discounts=discounts)


def _ctx_ids(tables, k: int, row: int, B: int) -> np.ndarray:
    """The word ids (oldest first) of row ``row`` of the order-k count table."""
    return ngram_ids([t.keys for t in tables], k, [row], B)[0]


def _compute_bows(k: int, tables, keys, suffix, logp, has, bow, B, voc, nonevent, V, logbuf) -> None:
    """SRILM's computeBOWs(k): backoff weights of the order-k contexts (k = 0: leftover unigram mass)."""
    hi = k + 1
    rows = np.flatnonzero(has[hi])
    par = keys[hi][rows] // B if hi > 1 else np.zeros(len(rows), np.int64)
    w = keys[hi][rows] % B
    n_ctx = len(tables[k])
    num = 1.0 - np.bincount(par, weights=lp2p(logp[hi][rows]), minlength=n_ctx)
    num = np.where(np.abs(num) < PROB_EPSILON, 0.0, num)
    if k == 0:
        m = float(num[0])
        if m < 0:
            logbuf.append(f"BOW numerator for context \"\" is {m:g} < 0")
            return
        event = ~nonevent
        zeroton = event & ~(has[1] & np.isfinite(logp[1]))
        nz = int(zeroton.sum())
        if nz:
            if m > 0:
                logbuf.append(f"warning: distributing {m:g} left-over probability mass over {nz} zeroton words")
            logp[1][zeroton] = p2lp(m / nz) if m > 0 else NEG_INF32
            has[1][zeroton] = True
        elif m > 0:
            logbuf.append(f"warning: distributing {m:g} left-over probability mass over all {V} words")
            add = m / V
            idx = np.flatnonzero(event & has[1])
            logp[1][idx] = p2lp(lp2p(logp[1][idx]) + add)
        return
    lower = _bo_lookup(keys, suffix, logp, has, bow, B, suffix[k][par], k - 1, w)
    den = 1.0 - np.bincount(par, weights=lp2p(lower), minlength=n_ctx)
    den = np.where(den < PROB_EPSILON, 0.0, den)  # SRILM 1.7.3: a non-positive denominator counts as zero
    ctxs = np.unique(par)
    nu, de = num[ctxs], den[ctxs]
    rescale = (de == 0) & (nu > PROB_EPSILON)
    neg = ~rescale & (nu < 0)
    bad_den = ~rescale & ~neg & (de < 0) & (nu > PROB_EPSILON)
    zero_both = ~rescale & ~neg & ~bad_den & (de <= 0)
    normal = ~(rescale | neg | bad_den | zero_both)
    with np.errstate(divide="ignore", invalid="ignore"):
        b = (np.log10(nu) - np.log10(de)).astype(F32)
    out = np.where(normal, b, F32(0)).astype(F32)
    out = np.where(neg | bad_den, NEG_INF32, out).astype(F32)
    bow[k][ctxs] = out
    for ci, n_, d_ in zip(ctxs[neg], nu[neg], de[neg]):
        logbuf.append(f"BOW numerator for context \"{_ctx_text(voc, _ctx_ids(tables, k, int(ci), B))}\" is {n_:g} < 0")
    for ci, n_, d_ in zip(ctxs[bad_den], nu[bad_den], de[bad_den]):
        logbuf.append(f"BOW denominator for context \"{_ctx_text(voc, _ctx_ids(tables, k, int(ci), B))}\" is {d_:g} <= 0,numerator is {n_:g}")
    if rescale.any():
        sc = np.zeros(n_ctx, dtype=F32)
        scale_ctx = ctxs[rescale]
        sc[scale_ctx] = (-p2lp(1.0 - nu[rescale])).astype(F32)
        flag = np.zeros(n_ctx, dtype=bool)
        flag[scale_ctx] = True
        sel = rows[flag[par]]
        logp[hi][sel] = (logp[hi][sel] + sc[par[flag[par]]]).astype(F32)
        for ci in scale_ctx:
            logbuf.append(f"BOW denominator for context \"{_ctx_text(voc, _ctx_ids(tables, k, int(ci), B))}\" is zero; scaling probabilities to sum to 1")


def _compact(keys, logp, has, bow, node, suffix, B: int, N: int):
    """Drop the count-table rows that are neither in the model nor context nodes."""
    nk, nl, nh, nb, nn, ns = [keys[0]], [logp[0]], [has[0]], [bow[0]], [node[0]], [suffix[0]]
    remap_prev = np.zeros(1, dtype=np.int64)
    for k in range(1, N + 1):
        if k == 1:
            keep = np.ones(len(keys[1]), dtype=bool)
        else:
            keep = has[k] | node[k]
        remap = np.full(len(keys[k]), -1, dtype=np.int64)
        remap[keep] = np.arange(int(keep.sum()), dtype=np.int64)
        if k == 1:
            nk.append(keys[1])
            ns.append(np.zeros(len(keys[1]), np.int64))
        else:
            kk = keys[k][keep]
            newpar = remap_prev[kk // B]
            nk.append(newpar * B + kk % B)
            sfx = suffix[k][keep]
            ns.append(np.where(sfx >= 0, remap_prev[sfx], -1))
        nl.append(logp[k][keep])
        nh.append(has[k][keep])
        nb.append(bow[k][keep])
        nn.append(node[k][keep])
        remap_prev = remap
    return nk, nl, nh, nb, nn, ns
