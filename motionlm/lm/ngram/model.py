"""The backoff n-gram model: storage, float32 lookup (SRILM's wordProbBO) and the Scorer protocol.

Storage, one :class:`OrderTable` per order k = 0..order (``lm.tables[k]``), each a set of parallel
arrays over the order's rows:

- ``keys`` int64, sorted: the row's key ``parent_row * B + word`` (``parent_row`` the row of the
  (k-1)-word prefix, ``B`` the vocabulary size); order 1 is dense (row == word id), order 0 is the
  single empty context, row 0;
- ``logp`` float32 log10 probability (``-inf`` = log 0, written ``-99``), meaningful where ``has``;
- ``has`` bool: the n-gram has a probability (it is in the model, the ARPA file lists it);
- ``bow`` float32 backoff weight (0 where there is none);
- ``node`` bool: the n-gram is a context node of SRILM's trie, so the ARPA file carries its bow
  (never at the top order);
- ``suffix`` int64: the row (order k-1) of the n-gram without its oldest word.

The tables are closed under prefixes and suffixes: every context and backed-off context of a row is
a row. All arithmetic that SRILM does in float32 (``LogP``) is done in float32, in the same order;
probabilities are double (``Prob``). See shared/docs/srilm-compat.md.

Also here, the table routines every model maker shares: building the tables of explicit n-grams
(:func:`ngram_tables`: :meth:`NgramLM.from_ngrams`, the ARPA reader, the static mixture), dropping
unused rows (:func:`compact_tables`: estimation and pruning) and key lookups (:func:`find_keys`).
Estimation is ``estimation.py``; SRILM's backoff weights (computeBOW,
distributeProb, recomputeBOWs) and the vectorised wordProbBO the model makers use are
``backoff.py``; the ARPA format is ``arpa.py``, which knows no model: :meth:`NgramLM.read_arpa`
builds one from the n-grams it reads.
"""

from __future__ import annotations

from itertools import chain
from collections.abc import Hashable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from motionlm.lm import _kernels as kernels
from motionlm.lm.ngram import arpa
from motionlm.lm.ngram.counts import ngram_ids
from motionlm.lm.ngram.discount import Discount
from motionlm.lm.ngram.index import KeyIndex
from motionlm.lm.ngram.rows import unique_rows
from motionlm.lm.scoring import Vocabulary

F32 = np.float32
NEG_INF32 = np.float32(-np.inf)


@dataclass(frozen=True, slots=True, eq=False)
class OrderTable:
    """The rows of one order of a model (see the module doc). Frozen: the arrays are fixed, their
    values are not (estimation, pruning and recomputeBOWs fill them in place)."""

    keys: np.ndarray  # int64, sorted: parent_row * B + word
    logp: np.ndarray  # float32 log10 p, where has
    has: np.ndarray  # bool: an n-gram of the model
    bow: np.ndarray  # float32 backoff weight, 0 where none
    node: np.ndarray  # bool: a context node (the ARPA file carries its bow)
    suffix: np.ndarray  # int64: row (order - 1) without the oldest word

    @classmethod
    def blank(cls, keys: np.ndarray, suffix: np.ndarray) -> "OrderTable":
        """A table over ``keys`` with no n-gram yet: no probability (log 0), bow 0, no node."""
        n = len(keys)
        return cls(keys, np.full(n, NEG_INF32, dtype=F32), np.zeros(n, dtype=bool), np.zeros(n, dtype=F32),
                   np.zeros(n, dtype=bool), suffix)

    @classmethod
    def root(cls) -> "OrderTable":
        """Order 0: the empty context, row 0 (probability 1, a node, bow 0)."""
        return cls(np.zeros(1, np.int64), np.zeros(1, F32), np.ones(1, bool), np.zeros(1, F32), np.ones(1, bool),
                   np.zeros(1, np.int64))

    def copy_values(self) -> "OrderTable":
        """A table whose values (logp, has, bow, node) are copies; keys and suffix are shared."""
        return OrderTable(self.keys, self.logp.copy(), self.has.copy(), self.bow.copy(), self.node.copy(), self.suffix)


class NgramLM:
    """A backoff n-gram model with SRILM's semantics; implements motionlm.lm.scoring.Scorer.

    Build with :func:`~motionlm.lm.ngram.estimation.estimate`, :meth:`read_arpa` or :meth:`from_ngrams`.
    ``order`` is the order it scores with; ``tables[k]`` is the :class:`OrderTable` of order k = 0..order
    (see the module doc). States are tuples of token ids: the longest suffix of the history that still matters.
    """

    def __init__(self, vocab: Vocabulary, order: int, tables: Sequence[OrderTable], *, unk: bool,
                 estimation_log: Sequence[str] = (), discounts: Sequence[Discount] = (),
                 file_counts: Mapping[int, int] | None = None, _precomputed: tuple | None = None) -> None:
        self.vocab = vocab
        self.order = int(order)
        self.base = len(vocab)
        self.tables = tuple(tables)
        self.open_vocabulary = bool(unk)
        self.estimation_log = tuple(estimation_log)
        self.discounts = tuple(discounts)
        self._finish(*(_precomputed or ()))
        self.file_counts = dict(file_counts) if file_counts is not None else self.ngram_counts()

    @classmethod
    def from_ngrams(cls, vocab: Vocabulary, order: int, explicit: Mapping, nodes: Mapping | None = None, *,
                    unk: bool, file_counts: Mapping[int, int] | None = None) -> "NgramLM":
        """The model of explicit n-grams: ``explicit[k] = (ids (n, k) int64, float32 log10 p, float32
        bow with NaN where the n-gram carries none, or None)`` for k = 1..order, distinct n-grams in
        ``vocab`` ids; ``nodes[k]``: ids of further context nodes (see :func:`ngram_tables`).

        unk: open vocabulary. file_counts: the ARPA header's counts, when read from a file. (A
        static mixture recomputes the backoff weights of :func:`ngram_tables` first: ``mix.py``.)"""
        return cls(vocab, order, ngram_tables(len(vocab), order, explicit, nodes), unk=unk, file_counts=file_counts)

    # ---------------------------------------------------------------- internals
    def _finish(self, spans: Mapping | None = None, fast: Mapping | None = None) -> None:
        """The scoring caches, per order k (lists indexed by k; the storage is ``tables``):
        ``_fstart[k]``/``_fend[k]`` the span of order-(k+1) rows continuing each order-k row,
        ``_rel[k]`` whether an order-k row is a state worth keeping (explicit followers or a bow),
        ``_fast[k]`` :meth:`_fast_tables`; ``_uni`` the unigram log10 p (log 0 where none).
        ``spans[k]`` / ``fast[k]``: :meth:`_spans` / :meth:`_fast_tables` precomputed (the binary
        model file stores them, ``binary.py``)."""
        n = self.order
        B = self.base
        T = self.tables
        self._fstart = [None] * (n + 1)
        self._fend = [None] * (n + 1)
        self._rel = [None] * (n + 1)
        for k in range(1, n):
            bounds, rel = spans[k] if spans is not None else self._spans(k)
            self._fstart[k], self._fend[k] = bounds[:-1], bounds[1:]
            self._rel[k] = rel
        self._uni = np.where(T[1].has, T[1].logp, NEG_INF32).astype(F32)
        self._unk = self.vocab.unk_id
        if not self.open_vocabulary:
            self._uni[self._unk] = NEG_INF32  # closed vocabulary: <unk> is a non-event
        self._row_cache: dict[tuple, int] = {(): 0}
        self._fast: list[tuple | None] = [None] * (n + 1)
        for k, t in (fast or {}).items():
            self._fast[k] = t
        self._lp_cache: dict[tuple, np.ndarray] = {}
        self._bos = self.vocab.bos_id
        self._kern = None  # the compiled query kernels over these tables (:meth:`_kernel`)

    def _spans(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """(bounds, rel) of order k < order: the order-(k+1) rows continuing order-k row r are
        ``bounds[r]:bounds[r + 1]`` (int64, one more than the rows); ``rel`` (bool) marks the rows
        with explicit followers or a non-zero bow (the states :meth:`advance` keeps)."""
        B, lo, hi = self.base, self.tables[k], self.tables[k + 1]
        bounds = np.searchsorted(hi.keys, np.arange(len(lo.keys) + 1, dtype=np.int64) * B)
        rel = np.zeros(len(lo.keys), dtype=bool)
        rel[hi.keys[hi.has] // B] = True
        rel |= lo.bow != 0
        return bounds, rel

    def _row(self, ids: tuple) -> int:
        """Row of the n-gram ``ids`` in its order's table, -1 where absent (cached)."""
        r = self._row_cache.get(ids)
        if r is not None:
            return r
        k = len(ids)  # <= order: every caller cuts the history to order - 1 words
        if k == 1:
            r = int(ids[0])
        else:
            p = self._row(ids[:-1])
            if p < 0:
                r = -1
            else:
                key = p * self.base + int(ids[-1])
                keys = self.tables[k].keys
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

    def logprobs(self, states: Sequence[Hashable], candidates: Sequence[int] | None = None) -> np.ndarray:
        """(B, V) log10 P(token | state) for every token id, in SRILM's float32 arithmetic; with
        ``candidates`` (C token ids) only those columns, (B, C), the same values.

        Full rows are computed for the whole batch at once (vectorised over states and levels)
        and cached per state, so a planner re-expanding a state pays nothing. Candidate columns
        cost O(B x C), not O(B x V): a planner that knows a state's possible successors asks for
        those only (rows already cached are sliced).

        Good: lm.logprobs(states, candidates=successor_ids)   # (B, C): 50k-word vocabularies too
        Bad:  lm.logprobs(states)[:, successor_ids]           # writes B x V values first
        """
        if candidates is not None:
            return self._candidate_logprobs(states, np.asarray(candidates, dtype=np.int64).reshape(-1))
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

    def logprob(self, state: Hashable, token: int) -> float:
        """log10 P(token | state): one entry of :meth:`logprobs` (the same float32 value, as a
        float), without computing a row: the state's context rows and the token's n-grams are
        looked up in the hash indexes by the compiled kernel (``motionlm/lm/_ckernels.c``), about as fast as
        kenlm's ``BaseScore``. Raises IndexError for an id outside the vocabulary.

        Good: for tok in successors: lm.logprob(state, tok)   # well under a microsecond each
        Bad:  for tok in successors: lm.logprobs([state])[0, tok]   # copies a V-row per call
        """
        return self._kernel().logprob(state, token)

    def _kernel(self):
        """The compiled query kernels (``_kernels.Model``) over this model's scoring tables
        (:meth:`_fast_tables`), built on first use. They read the arrays in place: a model's
        values are fixed once it scores (estimation and pruning fill them before)."""
        k = self._kern
        if k is None:
            orders = []
            for j in range(2, self.order + 1):
                index, lp_or_nan, _ = self._fast_tables(j)
                slots, shift = index.parts()
                orders.append((index.keys, slots, shift, lp_or_nan))
            bows = [self._fast_tables(j)[2] for j in range(1, self.order)]
            k = self._kern = kernels.Model(self.base, self.order, self._bos, self._unk, not self.open_vocabulary,
                                           np.ascontiguousarray(self._uni, F32), bows, orders)
        return k

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        state["_kern"] = None  # a compiled object: rebuilt on first use after unpickling
        return state

    def _candidate_logprobs(self, states: Sequence[Hashable], cands: np.ndarray) -> np.ndarray:
        """``logprobs(states, candidates)``: (B, C) float64, every (state, candidate) pair in the
        compiled kernel (rows already cached are sliced)."""
        S, C, B = len(states), len(cands), self.base
        if C and (cands.min() < 0 or cands.max() >= B):
            raise IndexError(f"candidate token ids must be in 0..{B - 1}")
        out = np.empty((S, C), dtype=np.float64)
        todo, rest = [], []
        keep = self.order - 1
        cache = self._lp_cache
        for i, st in enumerate(states):
            row = cache.get(tuple(st)[-keep:] if keep else ()) if cache else None
            if row is not None:
                out[i] = row[cands]
            else:
                todo.append(i)
                rest.append(st)
        if not todo or not C:
            return out
        res = out if len(todo) == S else np.empty((len(todo), C), dtype=np.float64)
        self._kernel().candidates(rest, np.ascontiguousarray(cands, np.int64), res)
        res[:, cands == self._bos] = -np.inf
        if not self.open_vocabulary:
            res[:, cands == self._unk] = -np.inf
        if res is not out:
            out[todo] = res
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
            bows[idx, j] = self.tables[j].bow[r]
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
            hi = self.tables[j + 1]
            keep = hi.has[fol]
            rep, fol = rep[keep], fol[keep]
            ws = hi.keys[fol] % B
            res[rep, ws] = (hi.logp[fol] + tail[rep, j]).astype(F32)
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
        out = np.empty(n, dtype=np.float64)
        self._kernel().score(seq, is_tgt, out[1:])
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
            tab = self.tables[k]
            bow_pad = np.append(tab.bow, F32(-0.0)).astype(F32) if k < self.order else np.zeros(1, F32)
            if k == 1:
                t = (None, None, bow_pad)
            else:
                lp = np.where(tab.has, tab.logp, F32(np.nan)).astype(F32)
                t = (KeyIndex(tab.keys), np.append(lp, F32(np.nan)).astype(F32), bow_pad)
            self._fast[k] = t
        return t

    def lookup(self, context: Sequence[int], word: int) -> tuple[float, int]:
        """(log10 P(word | context), length of the n-gram used): SRILM's wordProbBO and the
        ``[Ngram]`` of ``ngram -debug 2`` (0 where no n-gram of the word is found). ``context``: ids,
        most recent last; only its last order-1 ids are used."""
        ctx = tuple(int(c) for c in context)[-(self.order - 1):] if self.order > 1 else ()
        word = int(word)
        uni = self.tables[1]
        if word == self._unk and not self.open_vocabulary:
            # no probability; SRILM still finds the -99 unigram a file may give <unk>: [1gram], not [OOV]
            return float("-inf"), int(bool(uni.has[word]))
        if uni.has[word]:
            logp, found = uni.logp[word], 1
        else:
            logp, found = NEG_INF32, 0
        bow = F32(0)
        for j in range(1, len(ctx) + 1):
            r = self._row(ctx[-j:])
            if r < 0:
                break
            bow = F32(bow + self.tables[j].bow[r])
            i = self._row(ctx[-j:] + (word,))
            if i >= 0 and self.tables[j + 1].has[i]:
                logp, bow, found = self.tables[j + 1].logp[i], F32(0), j + 1
        return float(F32(logp + bow)), found

    def __repr__(self) -> str:
        counts = ", ".join(f"{k}:{int(self.tables[k].has.sum())}" for k in range(1, self.order + 1))
        return f"NgramLM(order={self.order}, vocab={len(self.vocab)}, ngrams={{{counts}}})"

    def ngram_counts(self) -> dict[int, int]:
        """Number of n-grams of every order in the model (the ARPA header)."""
        return {k: int(self.tables[k].has.sum()) for k in range(1, self.order + 1)}

    def ngrams(self, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(ids (n, k), log10 p float32, bow float32 with NaN where the n-gram carries none) of order k."""
        tab = self.tables[k]
        rows = np.flatnonzero(tab.has)
        ids = ngram_ids(self.tables, k, rows, self.base)
        bow = tab.bow[rows].astype(F32)
        if k < self.order:
            bow = np.where(tab.node[rows], bow, F32(np.nan))
        else:
            bow = np.full(len(rows), np.nan, dtype=F32)
        return ids, tab.logp[rows], bow

    # ---------------------------------------------------------------- I/O
    @classmethod
    def read_arpa(cls, path, order: int | None = None, *, unk: bool | None = None) -> "NgramLM":
        """Read an ARPA file written by SRILM, KenLM or :meth:`write_arpa` (plain, gzip-compressed,
        or ``"-"`` for standard input). With ``order``, n-grams above it are skipped (as ``ngram
        -order``). ``unk``: open vocabulary (as ``ngram -unk``); None: open when the file gives
        <unk> a probability. Raises ArpaFormatError naming file:line (``arpa.read_ngrams``)."""
        a = arpa.read_ngrams(path, order)
        return cls.from_ngrams(a.vocab, a.order, a.explicit, unk=a.unk_has_prob if unk is None else bool(unk),
                               file_counts=a.counts)

    def write_arpa(self, path) -> None:
        """Write SRILM's ARPA layout atomically (byte-identical for equal models; ``arpa.write_arpa``)."""
        arpa.write_arpa(self, path)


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


#: rows per span of :func:`context_spans`: estimation and the backoff weights work on one span of an
#: order's rows at a time, so that their float64 temporaries are a span's, not the whole order's
SPAN_ROWS = 1 << 15


def context_spans(keys: np.ndarray, base: int, n_ctx: int, max_rows: int | None = None) -> list[tuple[int, int, int, int]]:
    """Split the rows of one order (``keys`` sorted, ``parent_row * base + word``; ``n_ctx`` rows in
    the order below) into spans of whole contexts: ``(r0, r1, c0, c1)``, the rows ``r0:r1`` are
    every row whose context is in ``c0:c1``. The spans cover every row and every context, in order,
    about ``max_rows`` rows each (more where a context alone has more). Per
    context sums over a span (``np.bincount``) are therefore the whole order's, to the last bit.
    (A span holds at most ``max_rows`` rows besides its biggest context.)
    Order 1 (every row's context is row 0) is one span. ``max_rows`` None: ``SPAN_ROWS``."""
    max_rows = SPAN_ROWS if max_rows is None else max_rows
    n = len(keys)
    if n <= max_rows:
        return [(0, n, 0, n_ctx)]
    ctx = keys[max_rows::max_rows] // base  # the context of every max_rows-th row
    rows, first = np.unique(np.searchsorted(keys, ctx * base), return_index=True)  # where each starts
    ctx = ctx[first]
    rb = [0, *rows[rows > 0].tolist(), n]
    cb = [0, *ctx[rows > 0].tolist(), n_ctx]
    return list(zip(rb[:-1], rb[1:], cb[:-1], cb[1:]))


def ngram_tables(base: int, order: int, explicit: Mapping, nodes: Mapping | None = None) -> list[OrderTable]:
    """The tables of orders 0..order (see the module doc) of the explicit n-grams ``explicit[k] =
    (ids (n, k), float32 log10 p, float32 bow with NaN where an n-gram carries none, or None: no
    bows)`` for k = 1..order (a missing order has none), the n-grams distinct; ``nodes[k]``: ids
    (n, k) of further context nodes (k < order).

    Rows: every word (order 1), then per order the explicit n-grams and nodes closed under prefixes
    and suffixes (the table layout). Context nodes (SRILM's trie nodes, whose bows the ARPA file
    carries): the given ones, the n-grams with a bow (below the top order), the contexts of explicit
    n-grams, closed under suffixes (the trie path); the top order has none."""
    B = base
    empty = (np.zeros((0, 0), np.int64), np.zeros(0, F32), None)
    expl = [None] + [explicit.get(k, empty) for k in range(1, order + 1)]
    extra = {k: v for k, v in (nodes or {}).items() if 1 <= k < order and len(v)}
    # ---- closed (prefix and suffix) row sets per order, each in key (= lexicographic id) order;
    # the rows in order k's table of the parts deduplicated into sets[k] (its row i is sets[k][i]):
    # the explicit n-grams and nodes, and the prefixes and suffixes of order k+1's rows
    sets: list = [None] * (order + 2)
    sets[order + 1] = np.zeros((0, order + 1), dtype=np.int64)
    expl_rows: list = [None] * (order + 2)
    extra_rows: dict[int, np.ndarray] = {}
    prefix_rows: list = [None] * (order + 2)  # prefix_rows[k]: the rows (order k-1) of sets[k][:, :-1]
    suffix_rows: list = [None] * (order + 2)  # suffix_rows[k]: the rows (order k-1) of sets[k][:, 1:]
    for k in range(order, 1, -1):
        hi = sets[k + 1]
        parts = [expl[k][0].reshape(-1, k), hi[:, :-1], hi[:, 1:]]
        if k in extra:
            parts.append(extra[k])
        sets[k], inv = unique_rows(np.concatenate(parts, axis=0), B, return_inverse=True)
        ends = np.cumsum([len(x) for x in parts])
        expl_rows[k], prefix_rows[k + 1], suffix_rows[k + 1] = inv[:ends[0]], inv[ends[0]:ends[1]], inv[ends[1]:ends[2]]
        if k in extra:
            extra_rows[k] = inv[ends[2]:]
    expl_rows[1] = expl[1][0].reshape(-1, 1)[:, 0].astype(np.int64)  # order 1 is dense: a word's row is its id
    if 1 in extra:
        extra_rows[1] = extra[1][:, 0].astype(np.int64)
    prefix_rows[2], suffix_rows[2] = sets[2][:, 0].astype(np.int64), sets[2][:, 1].astype(np.int64)
    keys = [np.zeros(1, np.int64), np.arange(B, dtype=np.int64)]
    suffix = [np.zeros(1, np.int64), np.zeros(B, np.int64)]
    for k in range(2, order + 1):  # lexicographic order: the parents' rows ascend, so the keys come out sorted
        keys.append(prefix_rows[k] * B + sets[k][:, -1])
        suffix.append(suffix_rows[k])
    # ---- values and node flags
    tables = [OrderTable.root()]
    for k in range(1, order + 1):
        t = OrderTable.blank(keys[k], suffix[k])
        ids, lp, bw = expl[k]
        if len(ids):
            r = expl_rows[k]
            t.logp[r] = lp
            t.has[r] = True
            if bw is not None and k < order:
                okb = ~np.isnan(bw)
                t.bow[r[okb]] = bw[okb]
                t.node[r[okb]] = True
        if k in extra:
            t.node[extra_rows[k]] = True
        tables.append(t)
    for k in range(order - 1, 0, -1):
        nd, hi = tables[k].node, tables[k + 1]
        nd[hi.keys[hi.has] // B] = True
        nd[hi.suffix[hi.node]] = True
    return tables


def compact_tables(tables: Sequence[OrderTable], base: int) -> list[OrderTable]:
    """Drop the rows (above order 1) that are neither n-grams of the model nor context nodes,
    renumbering the rows that stay. The new keys and suffix rows are made ``SPAN_ROWS`` rows at a
    time (the temporaries of a span, not of the whole order). An order that keeps every row, above
    orders that kept every row, is the input table itself (its arrays shared, not copied: both
    callers, estimation and pruning, compact a workspace of their own and drop it)."""
    B = base
    out = [tables[0]]
    remap_prev = None  # the new row of every row of the order below, -1 if dropped; None: rows unchanged
    for k in range(1, len(tables)):
        t = tables[k]
        if k == 1:  # dense: every word stays
            out.append(OrderTable(t.keys, t.logp.copy(), t.has.copy(), t.bow.copy(), t.node.copy(), np.zeros(len(t.keys), np.int64)))
            continue
        keep = t.has | t.node
        if remap_prev is None and keep.all():
            out.append(t)
            continue
        top = k + 1 == len(tables)  # the top order's new row numbers are nobody's parents
        if not top:
            remap = np.cumsum(keep, dtype=np.int64)
            remap -= 1
            remap[~keep] = -1
        keys = np.empty(int(np.count_nonzero(keep)), dtype=np.int64)
        suffix = np.empty(len(keys), dtype=np.int64)
        o = 0
        for r0 in range(0, len(t.keys), SPAN_ROWS):
            kp = keep[r0:r0 + SPAN_ROWS]
            kk = t.keys[r0:r0 + SPAN_ROWS][kp]
            sfx = t.suffix[r0:r0 + SPAN_ROWS][kp]
            o1 = o + len(kk)
            if remap_prev is None:
                keys[o:o1] = kk
                suffix[o:o1] = sfx
            else:
                keys[o:o1] = remap_prev[kk // B] * B + kk % B
                suffix[o:o1] = np.where(sfx >= 0, remap_prev[np.maximum(sfx, 0)], -1)
            o = o1
        out.append(OrderTable(keys, t.logp[keep], t.has[keep], t.bow[keep], t.node[keep], suffix))
        del keep
        remap_prev = None if top else remap
    return out
