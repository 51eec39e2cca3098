"""ARPA back-off files: SRILM's writer (layout, strcmp sort order, ``%.7g`` of float32 values,
``-99`` for log 0) and a reader for SRILM's and KenLM's files (``-99`` or ``0`` for ``<s>``,
missing backoff weights, ``<unk>`` present or not). Malformed files raise ArpaFormatError with
``file:line``.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np

from motionlm._io import atomic_write_text
from motionlm.errors import ArpaFormatError
from motionlm.lm.ngram.counts import MAX_ORDER
from motionlm.lm.scoring import UNK, Vocabulary

F32 = np.float32
_NGRAM_RE = re.compile(r"^ngram\s+(\d+)\s*=\s*(\d+)\s*$")
_SECTION_RE = re.compile(r"^\\(\d+)-grams:\s*$")


def _fmt(x: float) -> str:
    if x == -np.inf or x <= -99:
        return "-99"
    return "%.7g" % float(x)


def arpa_text(lm) -> str:
    """The ARPA file SRILM's ``ngram-count -lm`` writes for ``lm``."""
    vocab = lm.vocab
    toks = vocab.tokens
    order_by_bytes = sorted(range(len(toks)), key=lambda i: toks[i].encode("utf-8"))
    rank = np.empty(len(toks), dtype=np.int64)
    rank[order_by_bytes] = np.arange(len(toks))
    counts = lm.ngram_counts()
    out = ["", "\\data\\"]
    out += [f"ngram {k}={counts[k]}" for k in range(1, lm.order + 1)]
    for k in range(1, lm.order + 1):
        out.append("")
        out.append(f"\\{k}-grams:")
        ids, lp, bow = lm.ngrams(k)
        if len(ids):
            sort_keys = [rank[ids[:, k - 1]]] + [rank[ids[:, j]] for j in range(0, k - 1)]
            perm = np.lexsort(sort_keys)
        else:
            perm = np.zeros(0, dtype=np.int64)
        words_txt = [" ".join(toks[t] for t in row) for row in ids[perm].tolist()]
        lps = lp[perm].tolist()
        bws = bow[perm].tolist()
        for wtxt, p, b in zip(words_txt, lps, bws):
            if b != b:  # NaN: no backoff weight
                out.append(f"{_fmt(p)}\t{wtxt}")
            else:
                out.append(f"{_fmt(p)}\t{wtxt}\t{_fmt(b)}")
    out.append("")
    out.append("\\end\\")
    return "\n".join(out) + "\n"


def write_arpa(lm, path: str | os.PathLike) -> Path:
    """Write ``lm`` to ``path`` atomically (no partial file on failure)."""
    return atomic_write_text(path, arpa_text(lm))


def _err(path, line: int, msg: str) -> ArpaFormatError:
    return ArpaFormatError(f"{path}:{line}: {msg}")


def _parse_float(tok: str, path, line: int, what: str) -> float:
    try:
        v = float(tok)
    except ValueError:
        raise _err(path, line, f"bad {what} {tok!r}: expected a number (log10 value)") from None
    if v != v:
        raise _err(path, line, f"bad {what} {tok!r}: NaN is not a log10 probability")
    return v


def read_arpa(path: str | os.PathLike, order: int | None = None, *, unk: bool | None = None):
    """Read an ARPA file into an NgramLM (see the module doc)."""
    from motionlm.lm.ngram.model import NgramLM

    p = Path(path)
    if order is not None and (isinstance(order, bool) or not isinstance(order, (int, np.integer)) or not 1 <= int(order) <= MAX_ORDER):
        raise ArpaFormatError(f"{path}: order={order!r}: expected an integer from 1 to {MAX_ORDER}")
    try:
        data = p.read_bytes()
    except FileNotFoundError:
        raise ArpaFormatError(f"{path}: no such file (give an ARPA back-off model file)") from None
    except IsADirectoryError:
        raise ArpaFormatError(f"{path}: is a directory, expected an ARPA file") from None
    if b"\x00" in data:
        line = data[: data.index(b"\x00")].count(b"\n") + 1
        raise _err(path, line, "NUL byte: this looks like a binary file (a KenLM binary?), expected an ARPA text file")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        line = data[: e.start].count(b"\n") + 1
        raise _err(path, line, f"not UTF-8 text ({e.reason}); expected an ARPA text file") from None
    lines = text.split("\n")
    i = 0
    n = len(lines)
    while i < n and lines[i].strip() != "\\data\\":
        i += 1
    if i == n:
        raise ArpaFormatError(f"{path}:1: missing \\data\\ header: not an ARPA file (it must start with a \\data\\ line)")
    i += 1
    declared: dict[int, int] = {}
    while i < n:
        s = lines[i].strip()
        if s == "":
            i += 1
            continue
        m = _NGRAM_RE.match(s)
        if m:
            k, c = int(m.group(1)), int(m.group(2))
            if not 1 <= k <= MAX_ORDER:
                raise _err(path, i + 1, f"'ngram {k}=...': order {k} is outside 1..{MAX_ORDER}")
            declared[k] = c
            i += 1
            continue
        break
    if not declared:
        raise _err(path, i + 1, "no 'ngram N=count' lines after \\data\\")
    max_k = max(declared)
    if sorted(declared) != list(range(1, max_k + 1)):
        raise _err(path, i + 1, f"header declares orders {sorted(declared)}: expected 1..{max_k}")
    use_n = max_k if order is None else min(int(order), max_k)
    entries: dict[int, tuple[list, list, list, list]] = {}
    seen_end = False
    cur = None
    section_line: dict[int, int] = {}
    while i < n:
        raw = lines[i]
        s = raw.strip()
        ln = i + 1
        i += 1
        if s == "":
            continue
        if s == "\\end\\":
            seen_end = True
            break
        m = _SECTION_RE.match(s)
        if m:
            k = int(m.group(1))
            if k not in declared:
                raise _err(path, ln, f"section \\{k}-grams: but the header declares orders 1..{max_k}")
            if k in entries:
                raise _err(path, ln, f"section \\{k}-grams: appears twice")
            cur = k
            section_line[k] = ln
            entries[k] = ([], [], [], [])
            continue
        if s.startswith("\\"):
            raise _err(path, ln, f"unexpected line {s[:40]!r}: expected an n-gram, a \\N-grams: section or \\end\\")
        if cur is None:
            raise _err(path, ln, f"n-gram line {s[:40]!r} before any \\N-grams: section")
        f = s.split()
        if len(f) not in (cur + 1, cur + 2):
            raise _err(path, ln, f"a {cur}-gram line needs a log10 probability, {cur} words and an optional backoff weight; "
                                 f"got {len(f)} fields: {s[:60]!r}")
        if cur > use_n:
            entries[cur][0].append(None)
            continue
        lp = _parse_float(f[0], path, ln, "log10 probability")
        bw = _parse_float(f[cur + 1], path, ln, "backoff weight") if len(f) == cur + 2 else None
        ent = entries[cur]
        ent[0].append(tuple(f[1:cur + 1]))
        ent[1].append(lp)
        ent[2].append(bw)
        ent[3].append(ln)
    if not seen_end:
        raise _err(path, n, "missing \\end\\: the file is truncated")
    for k, c in declared.items():
        got = len(entries.get(k, ([],))[0])
        if got != c:
            where = section_line.get(k, n)
            raise _err(path, where, f"the header declares ngram {k}={c} but the \\{k}-grams: section has {got} entries")
    # ---- vocabulary
    words: set[str] = set()
    for k in range(1, use_n + 1):
        for g in entries[k][0]:
            words.update(g)
    vocab = Vocabulary.build(words)
    B = len(vocab)
    index = vocab._index  # noqa: SLF001
    unk_open = False
    # ---- per-order id arrays, values
    listed_ids: list = [None]
    listed_lp: list = [None]
    listed_bw: list = [None]
    for k in range(1, use_n + 1):
        grams, lps, bws, lns = entries[k]
        ids = np.array([[index[t] for t in g] for g in grams], dtype=np.int64).reshape(len(grams), k)
        lp = np.array(lps, dtype=np.float64)
        lp32 = np.where(lp <= -99, -np.inf, lp).astype(F32)
        bw = np.array([np.nan if b is None or k == use_n else b for b in bws], dtype=np.float64)
        bw32 = np.where(bw <= -99, -np.inf, bw).astype(F32)
        listed_ids.append(ids)
        listed_lp.append(lp32)
        listed_bw.append(bw32)
        if k == 1 and UNK in index:
            j = np.flatnonzero(ids[:, 0] == index[UNK])
            unk_open = bool(len(j) and np.isfinite(lp32[j[0]]))
        # duplicates
        if len(ids) > 1:
            u, first, cnt = np.unique(ids, axis=0, return_index=True, return_counts=True)
            if (cnt > 1).any():
                dup = np.flatnonzero(cnt > 1)[0]
                later = [x for x in np.flatnonzero((ids == u[dup]).all(axis=1))][1]
                raise _err(path, lns[later], f"duplicate {k}-gram {' '.join(grams[later])!r}")
    # ---- closed (prefix and suffix) row sets per order
    sets: list = [None] * (use_n + 2)
    sets[use_n + 1] = np.zeros((0, use_n + 1), dtype=np.int64)
    for k in range(use_n, 1, -1):
        hi = sets[k + 1]
        parts = [listed_ids[k], hi[:, :-1], hi[:, 1:]]
        sets[k] = np.unique(np.concatenate(parts, axis=0), axis=0) if sum(len(x) for x in parts) else np.zeros((0, k), np.int64)
    keys = [np.zeros(1, np.int64), np.arange(B, dtype=np.int64)]

    def rows_of(ids: np.ndarray, k: int) -> np.ndarray:
        r = ids[:, 0].astype(np.int64)
        for j in range(2, k + 1):
            key = r * B + ids[:, j - 1]
            pos = np.searchsorted(keys[j], key)
            r = pos
        return r

    for k in range(2, use_n + 1):
        ids = sets[k]
        par = rows_of(ids[:, :-1], k - 1) if len(ids) else np.zeros(0, np.int64)
        kk = par * B + ids[:, -1]
        keys.append(np.sort(kk))
    logp = [np.zeros(1, F32)]
    has = [np.ones(1, bool)]
    bow = [np.zeros(1, F32)]
    hasbow = [np.zeros(1, bool)]
    suffix = [np.zeros(1, np.int64), np.zeros(B, np.int64)]
    for k in range(1, use_n + 1):
        nrow = len(keys[k])
        lpk = np.full(nrow, -np.inf, dtype=F32)
        hk = np.zeros(nrow, dtype=bool)
        bk = np.zeros(nrow, dtype=F32)
        hb = np.zeros(nrow, dtype=bool)
        ids = listed_ids[k]
        r = rows_of(ids, k) if len(ids) else np.zeros(0, np.int64)
        lpk[r] = listed_lp[k]
        hk[r] = True
        bw = listed_bw[k]
        okb = ~np.isnan(bw)
        bk[r[okb]] = bw[okb]
        hb[r[okb]] = True
        logp.append(lpk)
        has.append(hk)
        bow.append(bk)
        hasbow.append(hb)
        if k >= 2:
            sids = sets[k]
            # rows of sets[k] are in key order: recompute the ids of every row in key order
            par = rows_of(sids[:, :-1], k - 1)
            order_ = np.argsort(par * B + sids[:, -1], kind="stable")
            sids = sids[order_]
            suffix.append(rows_of(sids[:, 1:], k - 1))
    # ---- context nodes (for the bows the file carries on rewrite)
    node = [np.ones(1, bool)] + [np.zeros(len(keys[k]), bool) for k in range(1, use_n + 1)]
    for k in range(use_n - 1, 0, -1):
        nd = hasbow[k].copy()
        hk = keys[k + 1]
        nd[hk[has[k + 1]] // B if k + 1 > 1 else hk[has[k + 1]]] = True
        nd[suffix[k + 1][node[k + 1]]] = True
        node[k] = nd
    if use_n >= 1:
        node[use_n] = np.zeros(len(keys[use_n]), bool)
    file_counts = {k: len(entries[k][0]) for k in range(1, use_n + 1)}
    return NgramLM(vocab, use_n, keys, logp, has, bow, node, suffix, unk=unk_open if unk is None else bool(unk),
                   file_counts=file_counts)
