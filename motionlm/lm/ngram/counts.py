"""Vectorised n-gram counting with SRILM's ``ngram-count`` semantics.

Every sentence is ``<s> w1 ... wk </s>`` (one ``<s>``, one ``</s>``); for every start position
every prefix of length 1..N is counted once (shared/docs/srilm-compat.md, section 1).

The counts of order k live in a :class:`CountTable`: row r is an n-gram, identified by the key
``parent_row * B + last_word`` (``parent_row`` the row of its (k-1)-word prefix in the order
k-1 table, ``B`` the vocabulary size), keys sorted. Order 1 is dense: row == word id. Order 0 is
the single empty context, row 0. Tables are closed under prefixes and suffixes, so every
context and every backed-off context of a counted n-gram is a row.
"""

from __future__ import annotations

import os
from itertools import chain, repeat
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from motionlm.errors import CorpusFormatError
from motionlm.lm.scoring import BOS, EOS, UNK, Vocabulary

MAX_ORDER = 9


@dataclass(frozen=True)
class CountTable:
    """The counted n-grams of one order (see the module doc): sorted keys, counts, suffix rows."""

    order: int
    keys: np.ndarray  # int64, sorted: parent_row * B + word
    counts: np.ndarray  # int64
    suffix: np.ndarray  # int64: row (order - 1) of the n-gram without its oldest word
    base: int

    @property
    def parent(self) -> np.ndarray:
        return self.keys // self.base if self.order > 1 else np.zeros(len(self.keys), dtype=np.int64)

    @property
    def words(self) -> np.ndarray:
        return self.keys % self.base if self.order > 0 else np.zeros(0, dtype=np.int64)

    def __len__(self) -> int:
        return len(self.keys)


def build_vocabulary(sentences: list[list[str]], vocab_words: list[str] | None) -> Vocabulary:
    """The model vocabulary: specials first, then the sorted words (training words, or the -vocab list)."""
    if vocab_words is not None:
        return Vocabulary.build(vocab_words)
    return Vocabulary.build(set(chain.from_iterable(sentences)))


def encode(sentences: list[list[str]], vocab: Vocabulary) -> tuple[np.ndarray, np.ndarray, int]:
    """(seq, sent_end, oovs): the padded id stream ``<s> ... </s>`` of every sentence, for each
    position the exclusive end of its sentence, and the number of training words mapped to <unk>."""
    index = vocab._index  # noqa: SLF001 - same package family, hot path
    lengths = np.fromiter(map(len, sentences), dtype=np.int64, count=len(sentences))
    n_words = int(lengths.sum())
    ids = np.fromiter(map(index.get, chain.from_iterable(sentences), repeat(-1)), dtype=np.int64, count=n_words)
    oovs = int(np.count_nonzero(ids < 0))
    if oovs:
        ids[ids < 0] = vocab.unk_id
    padded = lengths + 2
    ends = np.cumsum(padded)
    starts = ends - padded
    seq = np.empty(int(ends[-1]) if len(ends) else 0, dtype=np.int64)
    seq[starts] = vocab.bos_id
    seq[ends - 1] = vocab.eos_id
    sent_of_word = np.repeat(np.arange(len(sentences), dtype=np.int64), lengths)
    seq[np.arange(n_words, dtype=np.int64) + 2 * sent_of_word + 1] = ids
    sent_end = np.repeat(ends, padded)
    return seq, sent_end, oovs


def count_ngrams(seq: np.ndarray, sent_end: np.ndarray, order: int, base: int) -> list[CountTable]:
    """Count every n-gram of orders 1..order; tables[0] is the empty context."""
    n = len(seq)
    positions = np.arange(n, dtype=np.int64)
    tables: list[CountTable] = [CountTable(0, np.zeros(1, np.int64), np.array([n], np.int64), np.zeros(1, np.int64), base)]
    row_prev = np.zeros(n, dtype=np.int64)  # row of the (k-1)-gram starting at each position
    for k in range(1, order + 1):
        valid = positions + k <= sent_end
        idx = positions[valid]
        if k == 1:
            keys = np.arange(base, dtype=np.int64)
            counts = np.bincount(seq, minlength=base).astype(np.int64)
            row = seq.copy()
            suffix = np.zeros(base, dtype=np.int64)
        else:
            key = row_prev[idx] * base + seq[idx + k - 1]
            keys, inv, counts = np.unique(key, return_inverse=True, return_counts=True)
            inv = inv.reshape(-1)
            counts = counts.astype(np.int64)
            row = np.full(n, -1, dtype=np.int64)
            row[idx] = inv
            suffix = np.empty(len(keys), dtype=np.int64)
            suffix[inv] = row_prev[idx + 1]  # the (k-1)-gram starting one position later
        tables.append(CountTable(k, keys.astype(np.int64), counts, suffix, base))
        row_prev = row
    return tables


def kn_modified_counts(tables: list[CountTable], k: int, bos_id: int, base: int) -> np.ndarray:
    """SRILM's Kneser-Ney count modification of order k (< N): the number of distinct (k+1)-grams
    x·g with a positive count, except for n-grams starting with <s>, which keep their raw counts."""
    t = tables[k]
    hi = tables[k + 1]
    mod = np.bincount(hi.suffix[hi.counts > 0], minlength=len(t)).astype(np.int64)
    first = first_words(tables, k, base)
    starts_bos = first == bos_id
    return np.where(starts_bos, t.counts, mod)


def first_words(tables: list[CountTable], k: int, base: int) -> np.ndarray:
    """The oldest word of every row of order k."""
    rows = np.arange(len(tables[k]), dtype=np.int64)
    for j in range(k, 1, -1):
        rows = tables[j].keys[rows] // base
    return rows  # order-1 rows are word ids


def ngram_ids(keys, k: int, rows, base: int) -> np.ndarray:
    """(len(rows), k) int64 word ids, oldest first, of the order-k ``rows``; ``keys[j]`` is the sorted
    key array of order j (a CountTable's or a model's: order-1 rows are word ids)."""
    r = np.asarray(rows, dtype=np.int64)
    out = np.empty((len(r), k), dtype=np.int64)
    for j in range(k, 1, -1):
        key = keys[j][r]
        out[:, j - 1] = key % base
        r = key // base
    if k:
        out[:, 0] = r
    return out


def read_text(path: str | os.PathLike) -> tuple[list[list[str]], int]:
    """SRILM ``-text``: one sentence per line, whitespace-separated tokens, empty lines ignored.

    Returns (sentences, number of lines). Raises CorpusFormatError naming the file and line for
    undecodable (binary) input, FileNotFoundError-derived CorpusFormatError for a missing file.
    """
    p = Path(path)
    try:
        data = p.read_bytes()
    except FileNotFoundError:
        raise CorpusFormatError(f"{path}: no such file (give an existing SRILM text file: one sentence per line)") from None
    except IsADirectoryError:
        raise CorpusFormatError(f"{path}: is a directory, expected an SRILM text file") from None
    if b"\x00" in data:
        line = data[: data.index(b"\x00")].count(b"\n") + 1
        raise CorpusFormatError(f"{path}:{line}: NUL byte: this looks like a binary file, expected UTF-8 text, one sentence per line")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        line = data[: e.start].count(b"\n") + 1
        raise CorpusFormatError(f"{path}:{line}: not UTF-8 text ({e.reason} at byte {e.start}); expected one sentence per line") from None
    lines = text.split("\n")
    if lines and lines[-1] == "":
        lines.pop()
    # SRILM separates words by spaces and tabs only
    sentences = [[w for w in ln.replace("\t", " ").split(" ") if w] for ln in lines]
    return [s for s in sentences if s], len(lines)


def write_counts(sentences: list[list[str]], order: int, path: str | os.PathLike, *, vocab: list[str] | None = None) -> Path:
    """SRILM ``-write``: every counted n-gram of orders 1..order with its raw count,
    ``w1 ... wk<TAB>count``, sorted (strcmp) depth first as ``ngram-count -sort -write`` does."""
    from motionlm._io import atomic_write_text

    voc = build_vocabulary(sentences, vocab)
    B = len(voc)
    seq, sent_end, _ = encode(sentences, voc)
    tables = count_ngrams(seq, sent_end, order, B)
    toks = voc.tokens
    keys = [t.keys for t in tables]
    rows: list[tuple[tuple[bytes, ...], str]] = []
    for k in range(1, order + 1):
        t = tables[k]
        nz = np.flatnonzero(t.counts > 0)
        ids = ngram_ids(keys, k, nz, B)
        for row, c in zip(ids.tolist(), t.counts[nz].tolist()):
            words = tuple(toks[x] for x in row)
            rows.append((tuple(w.encode("utf-8") for w in words), f"{' '.join(words)}\t{c}"))
    rows.sort(key=lambda x: x[0])
    return atomic_write_text(path, "".join(line + "\n" for _, line in rows))


__all__ = ["write_counts", "BOS", "EOS", "UNK", "MAX_ORDER", "CountTable", "build_vocabulary", "encode", "count_ngrams",
           "kn_modified_counts", "first_words", "ngram_ids", "read_text"]
