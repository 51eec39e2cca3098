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

import gzip
import os
from itertools import chain, repeat
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from motionlm._io import WORD_SEPARATORS, split_words, srilm_lines, srilm_sentences, text_lines
from motionlm.errors import CorpusFormatError
from motionlm.lm import _kernels as kernels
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


def encode(sentences: list[list[str]], vocab: Vocabulary, *, per_sentence: bool = False) -> tuple[np.ndarray, np.ndarray, int]:
    """(seq, sent_end, oovs): the padded id stream ``<s> ... </s>`` of every sentence, for each
    position the exclusive end of its sentence (``per_sentence``: for each sentence, as
    :func:`pad_sentences` gives it), and the number of training words mapped to <unk>."""
    index = vocab._index  # noqa: SLF001 - same package family, hot path
    lengths = np.fromiter(map(len, sentences), dtype=np.int64, count=len(sentences))
    n_words = int(lengths.sum())
    ids = np.fromiter(map(index.get, chain.from_iterable(sentences), repeat(-1)), dtype=np.int64, count=n_words)
    return pad_sentences(ids, lengths, vocab, per_sentence=per_sentence)


def pad_sentences(ids: np.ndarray, lengths: np.ndarray, vocab: Vocabulary, *,
                  per_sentence: bool = False) -> tuple[np.ndarray, np.ndarray, int]:
    """:func:`encode` from the word ids of every sentence end to end (``ids``, -1 for a word outside
    ``vocab``: it becomes <unk>) and the sentences' ``lengths`` (0 for an empty sentence, ``<s> </s>``). ``seq`` is int32 (word
    ids), ``sent_end`` int32 below 2**31 positions, else int64. ``per_sentence``: ``sent_end`` holds
    one value per sentence (int64, ascending, the last one ``len(seq)``) instead of one per position,
    as :func:`count_ngrams` takes it with ``per_sentence=True`` (4 bytes a position less)."""
    padded = np.asarray(lengths, dtype=np.int64) + 2
    ends = np.cumsum(padded)
    n = int(ends[-1]) if len(ends) else 0
    pos_type = np.int32 if n < 2**31 else np.int64
    starts = ends - padded
    seq = np.empty(n, dtype=np.int32)
    seq[starts] = vocab.bos_id
    seq[ends - 1] = vocab.eos_id
    inner = np.ones(n, dtype=bool)
    inner[starts] = False
    inner[ends - 1] = False
    seq[inner] = ids  # the words, in order, between each <s> and </s>
    del inner
    oov = seq < 0
    oovs = int(np.count_nonzero(oov))
    if oovs:
        seq[oov] = vocab.unk_id
    del oov
    if per_sentence:
        return seq, ends, oovs
    sent_end = np.repeat(ends.astype(pos_type), padded)
    return seq, sent_end, oovs


_PACKED_BITS = 64  # an n-gram's key and its position are sorted as one uint64 where their bits fit in it


def count_ngrams(seq: np.ndarray | list, sent_end: np.ndarray | None, order: int, base: int, *,
                 per_sentence: bool = False) -> list[CountTable]:
    """Count every n-gram of orders 1..order; tables[0] is the empty context. Order 1 is a
    bincount; order k >= 2 sorts one uint64 per position, the k-gram's key (its prefix's row *
    base + its last word) above the position's bits (``_kernels.ngram_keys``; ``np.sort`` of plain
    integers, several times faster than an argsort), and reads the rows, counts and suffixes off
    the sorted values (``_kernels.ngram_rows``). Where key and position do not fit in 64 bits the
    keys alone are argsorted. Rows per position are int32 (a table holds fewer than 2**31 rows);
    ``sent_end`` (the exclusive end of every position's sentence) is read as it is, with no
    per-position array of distances made from it.

    ``per_sentence``: ``sent_end`` holds the exclusive end of every sentence instead (ascending,
    the last one ``len(seq)``; :func:`pad_sentences` with ``per_sentence=True``): the same tables.

    ``seq`` may be the list ``[seq, sent_end]`` (``sent_end`` then None), which this function
    empties: holding the only references, it frees both, and the previous order's rows, once the
    last order's keys are made: those keys carry each n-gram's suffix row in their low bits instead
    of its position (``ngram_keys``' ``suffix_low``; an n-gram's positions all have the same
    suffix), so the last order's pass holds its sorted keys and its tables only, and keeps no row
    per position (nothing reads it): ``ngram-count``'s peak memory."""
    if isinstance(seq, list):
        held = seq
        seq, sent_end = held
        held.clear()
    n = len(seq)
    seq = np.ascontiguousarray(seq, dtype=np.int32)
    tables: list[CountTable] = [CountTable(0, np.zeros(1, np.int64), np.array([n], np.int64), np.zeros(1, np.int64), base),
                                CountTable(1, np.arange(base, dtype=np.int64), np.bincount(seq, minlength=base).astype(np.int64),
                                           np.zeros(base, dtype=np.int64), base)]
    pbits = max(1, (n - 1).bit_length())  # a position's bits
    row_prev = seq  # the row of the (k-1)-gram at each position (order 1: the word), -1 where none
    for k in range(2, order + 1):
        last = k == order
        # the low field: a position, or for the last order the suffix row, an order-(k-1) row: of
        # order >= 2 there are fewer than positions, but order 1 has a row per vocabulary word
        # (more than positions in a short text with a big vocabulary)
        low = max(pbits, (len(tables[k - 1]) - 1).bit_length()) if last else pbits
        if (len(tables[k - 1]) * base - 1).bit_length() + low <= _PACKED_BITS:
            srt = np.frombuffer(kernels.ngram_keys(seq, sent_end, row_prev, k, base, low, per_sentence, last), dtype=np.uint64)
            if last:  # the keys hold the suffix rows: the stream and the previous rows go before the sort
                seq = sent_end = row_prev = None
            srt.sort()
            positions, shift = None, low
        else:  # a vocabulary and corpus too big to pack: sort the keys alone, carrying their positions
            key = np.frombuffer(kernels.ngram_keys(seq, sent_end, row_prev, k, base, 0, per_sentence), dtype=np.uint64)
            perm = np.argsort(key, kind="stable")
            ends = np.repeat(sent_end, np.diff(sent_end, prepend=0)) if per_sentence else sent_end
            srt, positions, shift = key[perm], np.flatnonzero(ends - np.arange(n, dtype=ends.dtype) >= k)[perm], 0
            del key, perm, ends
        row = None if last else np.empty(n, dtype=np.int32)
        if last:
            seq = sent_end = None  # the last order reads only its sorted keys (and, unpacked, the previous rows)
        keys, counts, suffix = (np.frombuffer(a, dtype=np.int64) for a in kernels.ngram_rows(srt, shift, positions, row_prev, row))
        del srt, positions
        tables.append(CountTable(k, keys, counts, suffix, base))
        row_prev = row
    return tables


_TRIE_SPAN = 1 << 22  # rows per step where srilm_trie_rows marks prefixes


def srilm_trie_rows(tables: list[CountTable], order: int, base: int, zero_rows: tuple | None = None) -> list[np.ndarray | None]:
    """Per order k = 1..order, the rows of ``tables[k]`` that SRILM's count trie holds (None: all
    of them): the n-grams with a count or listed with count 0 (``zero_rows``, NgramCounts'), and
    every prefix of one (a trie node made on the way to it, count 0 where a counts file lacks it).
    The suffixes our tables add to be closed under suffixes (count 0) are not in it, nor unigrams
    of vocabulary words never counted. Index 0 is None (the empty context)."""
    out: list[np.ndarray | None] = [None] * (order + 1)
    child = None  # the rows of order k + 1 in the trie (None: all)
    for k in range(order, 0, -1):
        t = tables[k]
        m = t.counts > 0
        if zero_rows is not None and zero_rows[k] is not None:
            m |= zero_rows[k]
        if k < order:  # the prefixes of the next order's trie rows
            hi = tables[k + 1].keys
            for r0 in range(0, len(hi), _TRIE_SPAN):
                kc = hi[r0:r0 + _TRIE_SPAN]
                m[(kc if child is None else kc[child[r0:r0 + _TRIE_SPAN]]) // base] = True
        child = None if m.all() else m
        out[k] = child
    return out


def kn_modified_counts(tables: list[CountTable], k: int, nonevent: np.ndarray, base: int) -> np.ndarray:
    """SRILM's Kneser-Ney count modification of order k (< N): the number of distinct (k+1)-grams
    x·g with a positive count, except for n-grams starting with a non-event word (``nonevent``: a
    mask over word ids: <s>, -pau-, and <unk> in a closed vocabulary), which keep their raw counts
    (ModKneserNey::prepareCounts skips them: no word can precede a non-event start)."""
    t = tables[k]
    hi = tables[k + 1]
    mod = np.bincount(hi.suffix[hi.counts > 0], minlength=len(t)).astype(np.int64)
    first = first_words(tables, k, base)
    return np.where(nonevent[first], t.counts, mod)


def first_words(tables: list[CountTable], k: int, base: int) -> np.ndarray:
    """The oldest word of every row of order k."""
    rows = np.arange(len(tables[k]), dtype=np.int64)
    for j in range(k, 1, -1):
        rows = tables[j].keys[rows] // base
    return rows  # order-1 rows are word ids


def ngram_ids(tables, k: int, rows, base: int) -> np.ndarray:
    """(len(rows), k) int64 word ids, oldest first, of the order-k ``rows``; ``tables[j].keys`` is the
    sorted key array of order j (CountTables or a model's OrderTables: order-1 rows are word ids)."""
    r = np.asarray(rows, dtype=np.int64)
    out = np.empty((len(r), k), dtype=np.int64)
    for j in range(k, 1, -1):
        key = tables[j].keys[r]
        out[:, j - 1] = key % base
        r = key // base
    if k:
        out[:, 0] = r
    return out


PAUSE = "-pau-"  # SRILM's pause word: a non-event, counted as context, skipped in -ppl


def _input_text(path, what: str) -> str:
    """The decoded text of an input file: ``-`` is standard input, gzip is detected by its magic
    bytes, a leading UTF-8 byte-order mark is removed (only there: elsewhere it stays in its word)."""
    from motionlm._io import open_input

    try:
        data = open_input(path)
    except FileNotFoundError:
        raise CorpusFormatError(f"{path}: no such file (give an existing {what})") from None
    except IsADirectoryError:
        raise CorpusFormatError(f"{path}: is a directory, expected {what}") from None
    except gzip.BadGzipFile as e:  # its message already names the input
        raise CorpusFormatError(f"{e}; expected {what} (gzip-compressed or plain)") from None
    except OSError as e:
        raise CorpusFormatError(f"{path}: cannot read it ({e.strerror or e}); expected {what}") from None
    if b"\x00" in data:
        line = data[: data.index(b"\x00")].count(b"\n") + 1
        raise CorpusFormatError(f"{path}:{line}: NUL byte: this looks like a binary file, expected UTF-8 text ({what})")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        line = data[: e.start].count(b"\n") + 1
        raise CorpusFormatError(f"{path}:{line}: not UTF-8 text ({e.reason} at byte {e.start}); expected {what}") from None
    return text


def read_text(path: str | os.PathLike) -> tuple[list[list[str]], int]:
    """SRILM ``-text``/``-ppl`` input: one sentence per line, words separated by spaces, tabs and
    carriage returns (so CRLF files read as LF files), empty lines ignored, a UTF-8 BOM at the
    start of the file removed, gzip (by magic bytes) and ``-`` (standard input) read transparently.
    An explicit ``<s>`` first or ``</s>`` last on a line is dropped, since SRILM adds them only where
    they are missing (in mid-line they stay ordinary words); a line of tags only is an empty sentence.

    Returns (sentences, number of lines). Raises CorpusFormatError naming the file and line for a
    missing, binary or undecodable file.
    """
    text = _input_text(path, "SRILM text: one sentence per line")
    return [ws for _, ws in srilm_sentences(text)], len(text_lines(text))


def read_text_lines(path: str | os.PathLike) -> tuple[list[list[str]], list[list[str]]]:
    """``ngram -ppl``'s reading of ``path``: (the words of every non-empty line as written, which
    ``-debug 1`` echoes, tags included; its sentence, as :func:`read_text` returns it)."""
    rows = srilm_lines(_input_text(path, "SRILM text: one sentence per line"))
    return [words for _, words, _ in rows], [ws for _, _, ws in rows]


def read_vocab(path: str | os.PathLike) -> list[str]:
    """SRILM ``-vocab``: the first word of every non-empty line (further fields, such as a count
    column, are ignored, as Vocab::read ignores them)."""
    out = []
    for ln in text_lines(_input_text(path, "vocabulary file: one word per line")):
        ws = split_words(ln)
        if ws:
            out.append(ws[0])
    return out


@dataclass(frozen=True)
class NgramCounts:
    """Counted n-grams of orders 1..order over a vocabulary (``tables[0]`` is the empty context);
    what ``ngram-count`` holds after ``-text`` or ``-read``. ``oovs``: words mapped to <unk>."""

    vocab: Vocabulary
    tables: list[CountTable]
    oovs: int = 0
    #: per order (index 0: None), a bool mask of the rows a counts file lists with count 0, or None
    #: where it lists none (SRILM keeps such lines as nodes of its count trie: srilm_trie_rows)
    zero_rows: tuple | None = None

    @property
    def order(self) -> int:
        return len(self.tables) - 1


def count_sentences(sentences: list[list[str]], order: int, vocab_words: list[str] | None = None) -> NgramCounts:
    """Count ``sentences`` as ``ngram-count -text`` does (``vocab_words``: a fixed -vocab list;
    the pause word -pau-, always in SRILM's vocabulary, is kept where the text uses it)."""
    if vocab_words is not None and any(PAUSE in s for s in sentences):
        vocab_words = list(vocab_words) + [PAUSE]
    voc = build_vocabulary(sentences, vocab_words)
    *held, oovs = encode(sentences, voc, per_sentence=True)
    return NgramCounts(voc, count_ngrams(held, None, order, len(voc), per_sentence=True), oovs)


@dataclass(frozen=True)
class TextStats:
    """What ``ngram-count -debug 1`` reports of a ``-text`` file: its lines, non-empty sentences, words."""

    lines: int
    sentences: int
    words: int


def count_text(path: str | os.PathLike, order: int, vocab_words: list[str] | None = None) -> tuple[NgramCounts, TextStats]:
    """``ngram-count -text PATH``: count the text file as :func:`count_sentences` counts
    ``read_text(path)``'s sentences (the same counts, vocabulary and OOVs), but straight into
    int32 word ids (the compiled ``text_ids``: one pass over the text's bytes, no Python string
    per word, no list per sentence).

    Returns (counts, TextStats). Raises CorpusFormatError as :func:`read_text` does."""
    from motionlm._io import BOM

    text = _input_text(path, "SRILM text: one sentence per line")
    if text.startswith(BOM):
        text = text[1:]
    n_lines = text.count("\n") + (bool(text) and not text.endswith("\n"))  # the last line may lack its newline
    got = kernels.text_ids(text)  # words split on " \t\r" as SRILM splits them; every line ends in a 0
    assert got is not None, "a strictly decoded text has a UTF-8 form"
    del text
    tmp = np.frombuffer(got[0], dtype=np.int32)
    words: list[str] = got[1]  # words[i] has id i + 1 in tmp
    first_seen = {w: i for i, w in enumerate(words, start=1)}
    # ---- lines: drop an explicit <s> first and </s> last, as SRILM adds them only where missing
    ends = np.flatnonzero(tmp == 0)
    starts = np.concatenate((np.zeros(min(1, len(ends)), np.int64), ends[:-1] + 1))
    keep = tmp != 0
    bos_t, eos_t = first_seen.get(BOS, -1), first_seen.get(EOS, -1)
    drop_bos = (starts < ends) & (tmp[starts] == bos_t)  # tmp[starts] is the line end for an empty line
    last = np.maximum(ends - 1, 0)
    drop_eos = (starts + drop_bos < ends) & (tmp[last] == eos_t)
    keep[starts[drop_bos]] = False
    keep[last[drop_eos]] = False
    line_of = np.cumsum(tmp == 0, dtype=np.int32)
    line_of -= tmp == 0  # the line of every word: the line ends before it
    lengths = np.bincount(line_of[keep], minlength=len(ends)).astype(np.int64)
    del line_of
    lengths = lengths[ends > starts]  # every non-empty line is a sentence, a line of tags only an empty one
    # ---- the vocabulary and the final ids
    if vocab_words is not None and PAUSE in first_seen and np.any(tmp[keep] == first_seen[PAUSE]):
        vocab_words = list(vocab_words) + [PAUSE]
    voc = Vocabulary.build(words if vocab_words is None else vocab_words)  # <s>, </s>: always in it
    remap = np.fromiter(map(voc._index.get, chain((None,), words), repeat(-1)), dtype=np.int32, count=len(words) + 1)  # noqa: SLF001
    ids = remap[tmp[keep]]
    # the text's own word list and index, the per-line arrays: nothing below reads them (a few MB)
    del tmp, keep, got, words, first_seen, remap, ends, starts, drop_bos, drop_eos, last
    n_words = len(ids)
    *held, oovs = pad_sentences(ids, lengths, voc, per_sentence=True)
    del ids
    stats = TextStats(n_lines, len(lengths), n_words)
    del lengths
    return NgramCounts(voc, count_ngrams(held, None, order, len(voc), per_sentence=True), oovs), stats


def read_counts(path: str | os.PathLike, order: int, *, vocab_words: list[str] | None = None,
                limit_vocab: bool = False) -> NgramCounts:
    """SRILM ``-read``: a counts file, one ``w1 ... wk<TAB>count`` per line (any whitespace between
    fields, any order of lines, as ``ngram-count -write`` writes it). N-grams longer than ``order``
    are skipped; counts of the same n-gram add up. With ``vocab_words`` (``-vocab``) other words
    map to <unk>, or with ``limit_vocab`` (``-limit-vocab``) their n-grams are skipped.

    Raises CorpusFormatError (file:line) for a line without a count or with a bad count."""
    if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or not 1 <= int(order) <= MAX_ORDER:
        raise CorpusFormatError(f"{path}: order={order!r}: expected an integer from 1 to {MAX_ORDER}")
    grams: dict[int, dict[tuple[str, ...], int]] = {k: {} for k in range(1, order + 1)}
    for ln_no, ln in enumerate(text_lines(_input_text(path, "SRILM counts file: 'w1 ... wk<TAB>count' per line")), start=1):
        f = split_words(ln)
        if not f:
            continue
        if len(f) < 2:
            raise CorpusFormatError(f"{path}:{ln_no}: {ln[:60]!r}: expected an n-gram and its count ('w1 ... wk<TAB>count')")
        c = f[-1]
        if not c.isdigit() or not c.isascii():
            raise CorpusFormatError(f"{path}:{ln_no}: count {c!r} of {' '.join(f[:-1])!r}: expected a non-negative integer")
        k = len(f) - 1
        if k > MAX_ORDER:
            raise CorpusFormatError(f"{path}:{ln_no}: a {k}-gram: at most {MAX_ORDER} words per line")
        if k > order:
            continue
        g = tuple(f[:-1])
        d = grams[k]
        d[g] = d.get(g, 0) + int(c)
    words = {w for d in grams.values() for g in d for w in g}
    if vocab_words is not None:
        known = set(vocab_words) | {BOS, EOS, UNK}
        if PAUSE in words:
            vocab_words = list(vocab_words) + [PAUSE]
            known.add(PAUSE)
        voc = Vocabulary.build(vocab_words)
    else:
        known = None
        voc = Vocabulary.build(words)
    B = len(voc)
    index = voc._index  # noqa: SLF001
    unk = voc.unk_id
    ids_by_order: list = [None]
    counts_by_order: list = [None]
    oovs = 0
    for k in range(1, order + 1):
        d = grams[k]
        if limit_vocab and known is not None:
            d = {g: c for g, c in d.items() if all(w in known for w in g)}
        ids = np.array([[index.get(w, unk) for w in g] for g in d], dtype=np.int64).reshape(len(d), k)
        cnt = np.fromiter(d.values(), dtype=np.int64, count=len(d))
        if k == 1 and known is not None:
            oovs = int(cnt[ids[:, 0] == unk].sum()) if len(ids) else 0
        ids_by_order.append(ids)
        counts_by_order.append(cnt)
    tables = tables_from_ngrams(ids_by_order, counts_by_order, B)
    zero_rows: list[np.ndarray | None] = [None]  # the lines of count 0: nodes of SRILM's count trie
    for k in range(1, order + 1):
        rows = _rows_of(tables, ids_by_order[k][counts_by_order[k] == 0], B)
        rows = rows[tables[k].counts[rows] == 0]
        m = None
        if len(rows):
            m = np.zeros(len(tables[k]), dtype=bool)
            m[rows] = True
        zero_rows.append(m)
    return NgramCounts(voc, tables, oovs, tuple(zero_rows) if any(m is not None for m in zero_rows) else None)


def tables_from_ngrams(ids_by_order: list, counts_by_order: list, base: int) -> list[CountTable]:
    """CountTables (closed under prefixes and suffixes: missing ones get count 0) from per-order
    (n, k) id arrays and their counts; equal n-grams (e.g. two OOVs mapped to <unk>) add up."""
    order = len(ids_by_order) - 1
    sets: list = [None] * (order + 2)
    sets[order + 1] = np.zeros((0, order + 1), dtype=np.int64)
    for k in range(order, 1, -1):
        hi = sets[k + 1]
        parts = [ids_by_order[k], hi[:, :-1], hi[:, 1:]]
        allk = np.concatenate(parts, axis=0)
        sets[k] = np.unique(allk, axis=0) if len(allk) else np.zeros((0, k), np.int64)
    tables: list[CountTable] = []
    total = int(sum(int(c.sum()) for c in counts_by_order[1:2])) if order >= 1 else 0
    tables.append(CountTable(0, np.zeros(1, np.int64), np.array([total], np.int64), np.zeros(1, np.int64), base))
    c1 = np.bincount(ids_by_order[1][:, 0], weights=counts_by_order[1], minlength=base).astype(np.int64) if order else None
    tables.append(CountTable(1, np.arange(base, dtype=np.int64), c1, np.zeros(base, np.int64), base))
    for k in range(2, order + 1):
        S = sets[k]
        par = _rows_of(tables, S[:, :-1], base) if len(S) else np.zeros(0, np.int64)
        keys = par * base + S[:, -1]
        perm = np.argsort(keys, kind="stable")
        keys, S = keys[perm], S[perm]
        suffix = _rows_of(tables, S[:, 1:], base) if len(S) else np.zeros(0, np.int64)
        counts = np.zeros(len(keys), dtype=np.int64)
        ids = ids_by_order[k]
        if len(ids):
            np.add.at(counts, np.searchsorted(keys, _rows_of(tables, ids[:, :-1], base) * base + ids[:, -1]), counts_by_order[k])
        tables.append(CountTable(k, keys, counts, suffix, base))
    return tables


def _rows_of(tables: list[CountTable], ids: np.ndarray, base: int) -> np.ndarray:
    """The rows of the n-grams ``ids`` ((n, j), each one in ``tables[j]``) in ``tables[j]``."""
    r = ids[:, 0].astype(np.int64)
    for m in range(2, ids.shape[1] + 1):
        r = np.searchsorted(tables[m].keys, r * base + ids[:, m - 1])
    return r


def write_counts(counts: NgramCounts, path: str | os.PathLike) -> Path:
    """SRILM ``-write``: every counted n-gram of orders 1..order with its count,
    ``w1 ... wk<TAB>count``, sorted (strcmp) depth first as ``ngram-count -sort -write`` does
    (``-`` writes to standard output, a ``.gz`` name compresses)."""
    from motionlm._io import write_output

    voc, tables = counts.vocab, counts.tables
    B = len(voc)
    toks = voc.tokens
    rows: list[tuple[tuple[bytes, ...], str]] = []
    trie = srilm_trie_rows(tables, counts.order, B, counts.zero_rows)  # zero counts too: prefixes a counts file lacked
    for k in range(1, counts.order + 1):
        t = tables[k]
        nz = np.arange(len(t)) if trie[k] is None else np.flatnonzero(trie[k])
        ids = ngram_ids(tables, k, nz, B)
        for row, c in zip(ids.tolist(), t.counts[nz].tolist()):
            words = tuple(toks[x] for x in row)
            rows.append((tuple(w.encode("utf-8") for w in words), f"{' '.join(words)}\t{c}"))
    rows.sort(key=lambda x: x[0])
    return write_output(path, "".join(line + "\n" for _, line in rows))


def write_vocab(vocab_words, path: str | os.PathLike) -> Path:
    """SRILM ``-write-vocab``: one word per line, sorted bytewise (strcmp), always with SRILM's
    special words ``-pau-``, ``</s>``, ``<s>`` and ``<unk>``."""
    from motionlm._io import write_output

    words = sorted(set(vocab_words) | {PAUSE, BOS, EOS, UNK}, key=lambda w: w.encode("utf-8"))
    return write_output(path, "".join(w + "\n" for w in words))


__all__ = ["write_counts", "write_vocab", "read_counts", "read_vocab", "count_sentences", "tables_from_ngrams",
           "NgramCounts", "split_words", "WORD_SEPARATORS", "PAUSE", "BOS", "EOS", "UNK", "MAX_ORDER", "CountTable",
           "build_vocabulary", "encode", "pad_sentences", "count_text", "TextStats", "count_ngrams", "kn_modified_counts", "first_words", "ngram_ids", "read_text",
           "read_text_lines", "srilm_trie_rows"]
