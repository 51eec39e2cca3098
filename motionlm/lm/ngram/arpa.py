"""ARPA back-off files: SRILM's writer (layout, strcmp sort order, ``%.7g`` of float32 values,
``-99`` for log 0) and a strict reader for SRILM's and KenLM's files (``-99`` or ``0`` for ``<s>``,
missing backoff weights, ``<unk>`` present or not; plain, gzip-compressed or standard input).
Malformed files raise ArpaFormatError with ``file:line`` (the rules are listed above
:func:`read_ngrams`). A regular file is parsed by the C module (``_kernels.parse_arpa``, the same
rules and values); anything else -- every error included -- by the Python reader here, which
gives the messages.

This module knows the file format only: the writer takes any model with ``vocab``, ``order``,
``ngram_counts()`` and ``ngrams(k)``, the reader gives the file's n-grams (:class:`ArpaNgrams`).
``NgramLM.read_arpa`` / ``NgramLM.write_arpa`` (model.py, which imports this module) turn them
into a model and back.
"""

from __future__ import annotations

import contextlib
import gc
import gzip
import os
import re
from dataclasses import dataclass
from itertools import repeat
from pathlib import Path

import numpy as np

from motionlm._io import input_name, open_input, write_output
from motionlm.errors import ArpaFormatError
from motionlm.lm import _kernels as kernels
from motionlm.lm.ngram.counts import MAX_ORDER
from motionlm.lm.ngram.rows import first_repeat
from motionlm.lm.scoring import UNK, Vocabulary

F32 = np.float32
_NGRAM_RE = re.compile(r"ngram[ \t]+([0-9]+)[ \t]*=[ \t]*([0-9]+)\Z")  # on the line stripped of " \t\r"
_SECTION_RE = re.compile(r"\\([0-9]+)-grams:\Z")


def _fmt(x: float) -> str:
    if x == -np.inf or x <= -99:
        return "-99"
    return "%.7g" % float(x)


def _strcmp_order(rank: np.ndarray, ids: np.ndarray) -> np.ndarray:
    """The order SRILM writes the n-grams ``ids`` (n, k) in: ``np.lexsort`` of the words' byte ranks,
    keys (last word, w1, ..., w(k-1)), w(k-1) the primary one. Where the ranks of all k words fit in
    63 bits they are packed into one int64 and sorted once (n-grams are distinct: the same order)."""
    k = ids.shape[1]
    columns = [k - 1] + list(range(0, k - 1))  # lexsort's keys: the last one primary
    bits = max(1, int(len(rank) - 1).bit_length())
    if k * bits > 63:
        return np.lexsort([rank[ids[:, j]] for j in columns])
    packed = np.zeros(len(ids), dtype=np.int64)
    for j in reversed(columns):  # the primary key in the highest bits; one column's ranks at a time
        packed <<= bits
        packed |= rank[ids[:, j]]
    return np.argsort(packed)


#: lines per piece of :func:`arpa_pieces`: a piece is some 400 KB of text, whatever the model's size
ARPA_PIECE_LINES = 1 << 14


def arpa_pieces(lm):
    """The ARPA file SRILM's ``ngram-count -lm`` writes for ``lm``, UTF-8 encoded, as an iterator of
    bytes pieces (the header, each section's title, its lines ``ARPA_PIECE_LINES`` at a time, the
    end): n-grams sorted by their words' bytes (strcmp), the last word first; numbers as ``%.7g``
    of the float32 values (``-99`` for log 0); the backoff weight only where the n-gram is a
    context. The lines are written by the compiled ``arpa_section`` (every distinct value
    formatted once per piece, by Python's own ``%.7g``), byte for byte what the line-by-line
    :func:`_arpa_text_lines` writes. Made as they are consumed, so that a writer
    (:func:`write_arpa`) holds one piece of text at a time, not the whole file."""
    vocab = lm.vocab
    enc = [t.encode("utf-8") for t in vocab.tokens]
    order_by_bytes = sorted(range(len(enc)), key=enc.__getitem__)
    rank = np.empty(len(enc), dtype=np.int64)
    rank[order_by_bytes] = np.arange(len(enc))
    del order_by_bytes
    counts = lm.ngram_counts()
    yield ("\n\\data\\\n" + "".join(f"ngram {k}={counts[k]}\n" for k in range(1, lm.order + 1))).encode("ascii")
    for k in range(1, lm.order + 1):
        yield f"\n\\{k}-grams:\n".encode("ascii")
        ids, lp, bow = lm.ngrams(k)
        perm = _strcmp_order(rank, ids) if len(ids) else np.zeros(0, np.int64)
        for a in range(0, len(perm), ARPA_PIECE_LINES):
            rows = perm[a:a + ARPA_PIECE_LINES]
            yield kernels.arpa_section(np.ascontiguousarray(ids[rows], dtype=np.int64), k, enc,
                                       np.ascontiguousarray(lp[rows], dtype=F32), np.ascontiguousarray(bow[rows], dtype=F32))
        del ids, lp, bow, perm
    yield b"\n\\end\\\n"


def arpa_bytes(lm) -> bytes:
    """The ARPA file SRILM's ``ngram-count -lm`` writes for ``lm``, UTF-8 encoded (:func:`arpa_pieces`, joined)."""
    return b"".join(arpa_pieces(lm))


def arpa_text(lm) -> str:
    """The ARPA file SRILM's ``ngram-count -lm`` writes for ``lm`` (:func:`arpa_bytes`, decoded)."""
    return arpa_bytes(lm).decode("utf-8")


def _arpa_text_lines(lm) -> str:
    """:func:`arpa_text` line by line in Python: the reference the compiled writer is tested against."""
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
        for wtxt, p, b in zip(words_txt, lp[perm].tolist(), bow[perm].tolist()):
            if b != b:  # NaN: no backoff weight
                out.append(f"{_fmt(p)}\t{wtxt}")
            else:
                out.append(f"{_fmt(p)}\t{wtxt}\t{_fmt(b)}")
    out.append("")
    out.append("\\end\\")
    return "\n".join(out) + "\n"


def write_arpa(lm, path: str | os.PathLike) -> Path | None:
    """Write ``lm`` to ``path`` with :func:`motionlm._io.write_output`: atomically (no partial file
    on failure), gzip-compressed for a name ending in ``.gz``, to standard output for ``"-"``."""
    return write_output(path, arpa_pieces(lm))  # piece by piece: the file's text is never whole in memory


# ------------------------------------------------------------------ reader
#
# What read_ngrams accepts -- files that SRILM 1.7 (Ngram::read) and KenLM (lm/read_arpa.cc) both
# read without complaint:
#   * anything before the ``\data\`` line (SRILM skips it); ``ngram N=count`` lines for N = 1..max;
#     ``\N-grams:`` sections, each at most once, holding exactly the header's count of entries;
#     ``\end\`` (what follows it is ignored, as SRILM does).
#   * fields separated by spaces, tabs and carriage returns, SRILM's and KenLM's separators, so a
#     CRLF file reads like an LF one and a word may hold any other character (a no-break space, a
#     form feed, ...). A UTF-8 byte-order mark at the very start is skipped. The bytes may be
#     gzip-compressed (found by the magic bytes, whatever the name); ``-`` is standard input.
#   * numbers in C's decimal syntax, what printf's ``%g`` writes (SRILM, KenLM, our writer):
#     ``[-+]?(digits[.[digits]]|.digits)([eE][-+]?digits)?``, ASCII only; and for a log10
#     probability the literal ``-inf`` (glibc's ``%g`` of log 0, read by both toolkits). Spellings
#     only Python's float() takes are rejected: ``1_000``, ``-0_5``, ``infinity``, ``Inf``, ``nan``,
#     hexadecimal floats, non-ASCII digits, surrounding whitespace.
#   * a log10 probability is <= 0 (KenLM refuses a positive one, "Positive log probability";
#     SRILM warns and clamps it); -99 and below mean log 0 (SRILM writes -99, KenLM 0 for <s>).
#   * a backoff weight is finite (KenLM refuses +-inf and NaN, "Bad backoff"); -99 and below mean
#     log 0; positive weights are fine (SRILM writes them).
#   * no value outside the float32 range (|x| > 3.4028235e38), the type both toolkits store:
#     ``-1e999`` is no way to write log 0, ``-99`` is.
# Every violation raises ArpaFormatError("FILE:LINE: what was wrong: what was expected"); the
# first one in the file is reported (the header/section counts and duplicates after all lines).

_WS = " \t\r"  # SRILM's and KenLM's field separators, less the line end
# characters str.split() takes for whitespace that SRILM and KenLM keep inside a word
_OTHER_WS = re.compile("[\x0b\x0c\x1c-\x1f\x85\xa0\u1680\u2000-\u200a\u2028\u2029\u202f\u205f\u3000]")
_FIELDS = re.compile(r"[^ \t\r]+").findall
_MARK = re.compile(r"\n[ \t\r]*\\")  # a line starting with a backslash: \N-grams:, \end\ or an error
# over these characters float() takes what strtod does, and inf (str.translate deletes them: what is left is other)
_NUM_DELETE = str.maketrans("", "", "-+0123456789.eEinf\n")
_ASCII_OTHER_WS = bytes(range(0x0b, 0x0d)) + bytes(range(0x1c, 0x20))  # _OTHER_WS's ASCII characters
_KEEP_ASCII_OTHER_WS = bytes(b for b in range(256) if b not in _ASCII_OTHER_WS)  # bytes.translate deletes these
_NUM = re.compile(r"[-+]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][-+]?[0-9]+)?\Z")
_BOM = b"\xef\xbb\xbf"
_LP, _BW = "log10 probability", "backoff weight"


def _err(path, line: int, msg: str) -> ArpaFormatError:
    return ArpaFormatError(f"{path}:{line}: {msg}")


class _Section:
    """One ``\\k-grams:`` section: the fields of its non-blank lines, where they are, their values."""

    def __init__(self, k: int, line: int, seg: list[str], split) -> None:
        self.k, self.line = k, line  # line: the (1-based) line of the \k-grams: header
        fl = list(map(split, seg))
        while fl and not fl[-1]:
            fl.pop()
        if all(fl):
            self.rows = None  # entry j is on line line + 1 + j
        else:
            self.rows = [j for j, f in enumerate(fl) if f]
            fl = [f for f in fl if f]
        self.seg = seg  # the raw lines, for messages; seg and fields are dropped once parsed
        self.fields = fl
        self.n = len(fl)  # the number of entries
        self.lens: set[int] = set()
        self.lp = self.bw = None
        self.words: tuple = ()

    def line_of(self, j: int) -> int:
        return self.line + 1 + (j if self.rows is None else self.rows[j])

    def text_of(self, j: int) -> str:
        return self.seg[self.line_of(j) - self.line - 1].strip(_WS)


def _number_syntax(tok: str, what: str) -> str:
    """The message for ``tok``, not a valid ARPA number: what is wrong, what is expected."""
    expect = ("expected a decimal number such as -1.2345 or -2.5e-05 (-99 or -inf for log 0)" if what == _LP
              else "expected a decimal number such as -0.30103 or 1.5e-05 (-99 for log 0)")
    low = tok.lower().lstrip("+-")
    if low in ("nan", "nan(ind)", "1.#qnan", "1.#ind"):
        why = f"NaN is not a {what}"
    elif low in ("inf", "infinity", "1.#inf"):
        if what == _BW:
            why = "a backoff weight must be finite"
        elif tok.startswith("-"):
            why = "write log 0 as -inf in lower case, or -99"
        else:
            why = "+inf is a log10 probability above 0"
    elif "_" in tok:
        why = "'_' digit separators are not ARPA number syntax"
    elif low.startswith("0x"):
        why = "hexadecimal floats are not ARPA number syntax"
    elif not tok.isascii():
        why = "non-ASCII characters in a number"
    else:
        why = "not a number"
    return f"bad {what} {tok!r} ({why}): {expect}"


def _column(tokens, what: str) -> tuple[np.ndarray | None, int | None, str]:
    """Parse and check one number column: (float64 values, None, "") or (None, index of the first
    bad token, message)."""
    vals = None
    if not "\n".join(tokens).translate(_NUM_DELETE):  # 8x faster than a regular expression
        try:
            vals = np.fromiter(map(float, tokens), np.float64, count=len(tokens))
        except ValueError:
            pass
    if vals is None:  # the slow path finds the first malformed token
        for i, t in enumerate(tokens):
            if not (_NUM.match(t) or (what == _LP and t == "-inf")):
                return None, i, _number_syntax(t, what)
        raise AssertionError("unreachable: a token float() refuses fails the grammar")  # pragma: no cover
    # every token is now a C decimal number or one of inf, +inf, -inf
    with np.errstate(over="ignore"):
        bad = np.isinf(vals.astype(np.float32))
    if what == _LP:
        for i in np.flatnonzero(bad & (vals < 0)).tolist():
            if tokens[i] == "-inf":
                bad[i] = False
        bad |= vals > 0
    if not bad.any():
        return vals, None, ""
    i = int(np.argmax(bad))
    t, v = tokens[i], float(vals[i])
    if what == _LP and 0 < v < np.inf:
        msg = f"positive log10 probability {t} (a probability above 1): expected a value <= 0 (-99 or -inf for log 0)"
    elif t.lstrip("+-").startswith("i"):
        msg = _number_syntax(t, what)
    else:
        msg = (f"bad {what} {t!r} (absurd magnitude, outside the float32 range): expected a log10 value"
               + (" <= 0 (-99 or -inf for log 0)" if what == _LP else " (-99 for log 0)"))
    return None, i, msg


def _values(sec: _Section, name: str, upto: int | None = None) -> None:
    """Parse the numbers and words of ``sec`` (of its first ``upto`` entries), raising for the first bad line."""
    k = sec.k
    fl = sec.fields if upto is None else sec.fields[:upto]
    m = len(fl)
    cols = list(zip(*fl)) if m else [()] * (k + 1)  # every row has k+1 or k+2 fields: >= k+1 columns
    lp, bad_lp, msg_lp = _column(cols[0], _LP)
    bw = np.full(m, np.nan)
    bad_bw = None
    lens = sec.lens if upto is None else set(map(len, fl))
    if lens == {k + 2}:  # every entry has a backoff weight
        vals, bad_bw, msg_bw = _column(cols[k + 1], _BW)
        if vals is not None:
            bw = vals
    elif k + 2 in lens:  # some have
        pos = [j for j, f in enumerate(fl) if len(f) > k + 1]
        vals, b, msg_bw = _column([fl[j][k + 1] for j in pos], _BW)
        if vals is not None:
            bw[pos] = vals
        else:
            bad_bw = pos[b]
    if bad_lp is not None or bad_bw is not None:
        if bad_bw is None or (bad_lp is not None and bad_lp <= bad_bw):
            raise _err(name, sec.line_of(bad_lp), msg_lp)
        raise _err(name, sec.line_of(bad_bw), msg_bw)
    sec.lp, sec.bw, sec.words = lp, bw, tuple(cols[1:k + 1])
    if upto is None:
        sec.fields = sec.seg = None


_SEP = np.zeros(256, dtype=bool)
_SEP[[9, 10, 13, 32]] = True  # the bytes of "\t\n\r ": str.split()'s whitespace once _OTHER_WS is absent


def _fast_section(k: int, line: int, seg: list[str], use_n: int) -> _Section | None:
    """The section of the lines ``seg`` parsed as :class:`_Section`, ``_check_fields`` and
    ``_values`` would parse it, vectorised: the field count of every line from the bytes (numpy),
    the fields from one ``str.split`` of the whole section, the columns by slicing. None where
    anything is wrong (a line's field count, a number): the slow path then reports it, so errors
    are the same. Only for text without ``_OTHER_WS`` (there ``str.split`` splits on " \t\r\n")."""
    chunk = "\n".join(seg)
    raw = np.frombuffer(chunk.encode("utf-8"), dtype=np.uint8)
    sep = _SEP[raw]
    starts = np.flatnonzero(~sep & np.concatenate(([True], sep[:-1])))  # the first byte of every field
    line_ends = np.append(np.flatnonzero(raw == 10), len(raw))
    cnt = np.diff(np.searchsorted(starts, line_ends), prepend=0)  # fields per line of seg
    rows = np.flatnonzero(cnt)
    c = cnt[rows]
    if not ((c == k + 1) | (c == k + 2)).all():
        return None
    sec = _Section.__new__(_Section)
    sec.k, sec.line, sec.seg, sec.fields, sec.n = k, line, None, None, len(rows)
    sec.rows = None if not len(rows) or rows[-1] == len(rows) - 1 else rows.tolist()
    sec.lens = set(np.unique(c).tolist())
    sec.lp = sec.bw = None
    sec.words = ()
    if k > use_n:
        return sec
    flat = chunk.split()
    m = len(rows)
    if len(sec.lens) <= 1:  # every line has f fields: the columns are slices
        f = k + 1 if not sec.lens else int(c[0])
        lp_tok = flat[0::f]
        words = tuple(flat[1 + j::f] for j in range(k))
        has_bw = np.full(m, f == k + 2)
        bw_tok = flat[k + 1::f] if f == k + 2 else []
    else:
        first = np.cumsum(c) - c  # the index in flat of each line's first field
        obj = np.array(flat, dtype=object)
        lp_tok = obj[first].tolist()
        words = tuple(obj[first + 1 + j].tolist() for j in range(k))
        has_bw = c == k + 2
        bw_tok = obj[first[has_bw] + k + 1].tolist()
    lp, bad, _ = _column(lp_tok, _LP)
    if bad is not None:
        return None
    bw = np.full(m, np.nan)
    if len(bw_tok):
        vals, bad, _ = _column(bw_tok, _BW)
        if bad is not None:
            return None
        bw[has_bw] = vals
    sec.lp, sec.bw, sec.words = lp, bw, words
    return sec


def _check_fields(sec: _Section, name: str, use_n: int) -> None:
    k = sec.k
    sec.lens = lens = set(map(len, sec.fields))
    if lens <= {k + 1, k + 2}:
        return
    j = next(j for j, f in enumerate(sec.fields) if len(f) not in (k + 1, k + 2))
    if k <= use_n:
        _values(sec, name, upto=j)  # an earlier line's bad number comes first
    raise _err(name, sec.line_of(j), f"a {k}-gram line needs a log10 probability, {k} words and an optional backoff "
                                     f"weight; got {len(sec.fields[j])} fields: {sec.text_of(j)[:60]!r}")


def _load(path, name: str) -> str:
    """The text of the ARPA file ``path``: read (``-`` = stdin, gzip by magic bytes), BOM skipped, checked UTF-8."""
    try:
        data = open_input(path)
    except FileNotFoundError:
        raise ArpaFormatError(f"{name}: no such file (give an ARPA back-off model file)") from None
    except IsADirectoryError:
        raise ArpaFormatError(f"{name}: is a directory, expected an ARPA file") from None
    except gzip.BadGzipFile as e:
        raise ArpaFormatError(f"{e}: expected a complete gzip-compressed ARPA file") from None
    if data[:3] == _BOM:
        data = data[3:]
    for kind, tool, is_it in (("bzip2", "bunzip2", data[:3] == b"BZh" and data[3:4].isdigit()
                               and data[4:10] in (b"1AY&SY", b"\x17rE8P\x90")),
                              ("xz", "unxz", data[:6] == b"\xfd7zXZ\x00")):
        if is_it:
            raise _err(name, 1, f"this looks like a {kind}-compressed file: decompress it ({tool}) or gzip it; "
                                f"expected an ARPA text file, plain or gzip-compressed")
    if b"\x00" in data:
        line = data[: data.index(b"\x00")].count(b"\n") + 1
        raise _err(name, line, "NUL byte: this looks like a binary file (a KenLM binary?), expected an ARPA text file")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        line = data[: e.start].count(b"\n") + 1
        raise _err(name, line, f"not UTF-8 text ({e.reason}); expected an ARPA text file") from None


@contextlib.contextmanager
def _gc_paused():
    """Pause the cyclic garbage collector while parsing: the millions of acyclic lists and strings
    would trigger full collections over and over (5x slower). Reference counting still frees."""
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()


def _has_other_ws(text: str) -> bool:
    """Whether ``text`` holds an ``_OTHER_WS`` character (for ASCII text with ``bytes.translate``:
    ten times faster than the regular expression)."""
    if text.isascii():
        return bool(text.encode("ascii").translate(None, _KEEP_ASCII_OTHER_WS))
    return _OTHER_WS.search(text) is not None


def _parse(text: str, name: str, order: int | None) -> tuple[int, dict[int, _Section]]:
    """Validate ``text`` and split it into sections: (the order to use, {k: section for k <= max order})."""
    split = _FIELDS if _has_other_ws(text) else str.split
    lines = text.split("\n")
    n = len(lines)
    i = off = 0  # off: the offset of line i in text
    while i < n and lines[i].strip(_WS) != "\\data\\":
        off += len(lines[i]) + 1
        i += 1
    if i == n:
        raise ArpaFormatError(f"{name}:1: missing \\data\\ header: not an ARPA file (it must start with a \\data\\ line)")
    declared: dict[int, int] = {}
    while True:
        off += len(lines[i]) + 1
        i += 1
        if i == n:
            break
        s = lines[i].strip(_WS)
        if s == "":
            continue
        m = _NGRAM_RE.match(s)
        if not m:
            break
        k, c = int(m.group(1)), int(m.group(2))
        if not 1 <= k <= MAX_ORDER:
            raise _err(name, i + 1, f"'ngram {k}=...': order {k} is outside 1..{MAX_ORDER}")
        if k in declared:
            raise _err(name, i + 1, f"'ngram {k}=...' appears twice in the header")
        declared[k] = c
    if not declared:
        raise _err(name, i + 1, "no 'ngram N=count' lines after \\data\\")
    max_k = max(declared)
    if sorted(declared) != list(range(1, max_k + 1)):
        raise _err(name, i + 1, f"header declares orders {sorted(declared)}: expected 1..{max_k}")
    use_n = max_k if order is None else min(int(order), max_k)
    # the lines from line i on that start with a backslash, up to \end\
    marks: list[int] = []
    if i < n and lines[i].lstrip(_WS)[:1] == "\\":
        marks.append(i)
    if not (marks and lines[i].strip(_WS) == "\\end\\"):
        ln, pos = i, off
        for mm in _MARK.finditer(text, off):
            ln += text.count("\n", pos, mm.start() + 1)
            pos = mm.start() + 1
            marks.append(ln)
            if lines[ln].strip(_WS) == "\\end\\":
                break
    for j in range(i, marks[0] if marks else n):
        s = lines[j].strip(_WS)
        if s:
            raise _err(name, j + 1, f"n-gram line {s[:40]!r} before any \\N-grams: section")
    sections: dict[int, _Section] = {}
    seen_end = False
    for t, a in enumerate(marks):
        s = lines[a].strip(_WS)
        if s == "\\end\\":
            seen_end = True
            break
        m = _SECTION_RE.match(s)
        if not m:
            raise _err(name, a + 1, f"unexpected line {s[:40]!r}: expected an n-gram, a \\N-grams: section or \\end\\")
        k = int(m.group(1))
        if k not in declared:
            raise _err(name, a + 1, f"section \\{k}-grams: but the header declares orders 1..{max_k}")
        if k in sections:
            raise _err(name, a + 1, f"section \\{k}-grams: appears twice")
        seg = lines[a + 1:marks[t + 1] if t + 1 < len(marks) else n]
        sec = _fast_section(k, a + 1, seg, use_n) if split is str.split else None
        if sec is None:
            sec = _Section(k, a + 1, seg, split)
            _check_fields(sec, name, use_n)
            if k <= use_n:
                _values(sec, name)
            else:  # counted and laid out right: enough for a section n-gram -order does not use
                sec.fields = sec.seg = None
        sections[k] = sec
    if not seen_end:
        raise _err(name, n, "missing \\end\\: the file is truncated")
    for k, c in declared.items():
        got = sections[k].n if k in sections else 0
        if got != c:
            where = sections[k].line if k in sections else n
            raise _err(name, where, f"the header declares ngram {k}={c} but the \\{k}-grams: section has {got} entries")
        if k not in sections:  # "ngram k=0" and no section: an empty one
            sections[k] = _Section(k, n, [], split)
            if k <= use_n:
                _values(sections[k], name)
    return use_n, sections


@dataclass(frozen=True)
class ArpaNgrams:
    """The n-grams of an ARPA file (orders 1..order), as :func:`read_ngrams` reads them."""

    vocab: Vocabulary  # the file's words (Vocabulary.build: the specials first)
    order: int  # the order read: the file's, or less where read_ngrams was given one
    explicit: dict  # {k: (ids (n, k) int64, float32 log10 p, float32 bow, NaN where none; None at the top order)}
    unk_has_prob: bool  # the file gives <unk> a probability (SRILM then reads it as an open vocabulary)
    counts: dict  # {k: n}: the header's ``ngram k=n`` for k = 1..order


def read_ngrams(path: str | os.PathLike, order: int | None = None) -> ArpaNgrams:
    """Read and check an ARPA file (see the module doc and the rules above); ``NgramLM.read_arpa``
    builds the model of what it returns.

    ``path``: a file (plain or gzip-compressed, found by its magic bytes) or ``"-"`` for standard
    input. ``order``: read n-grams up to this order only (the higher sections are checked for
    layout and counted, their numbers not parsed, as ``ngram -order`` skips them).
    """
    name = input_name(path)
    if order is not None and (isinstance(order, bool) or not isinstance(order, (int, np.integer)) or not 1 <= int(order) <= MAX_ORDER):
        raise ArpaFormatError(f"{name}: order={order!r}: expected an integer from 1 to {MAX_ORDER}")
    text = _load(path, name)
    with _gc_paused():
        fast = _read_fast(text, order)
        if fast is not None:
            return fast
        use_n, sections = _parse(text, name, order)
        del text
        return _build(sections, use_n, name)


def _read_fast(text: str, order: int | None) -> ArpaNgrams | None:
    """What :func:`_parse` and :func:`_build` read from ``text``, parsed by the C module
    (``_kernels.parse_arpa``: the same rules, fields, numbers and float32 values), or None where the
    file is not plainly regular (any error, a section before ``\\1-grams:``, a word that is not a
    unigram, a duplicate n-gram): the Python reader then reads it and raises its exact message."""
    got = kernels.parse_arpa(text, 0 if order is None else int(order), MAX_ORDER)
    if got is None:
        return None
    use_n, words, orders = got
    vocab = Vocabulary.build(words)
    index = vocab._index  # noqa: SLF001
    vocab_id = np.fromiter(map(index.__getitem__, words), np.int64, count=len(words))  # unigram position -> id
    B = len(vocab)
    explicit: dict[int, tuple] = {}
    for k, (pos, lp, bw) in enumerate(orders, 1):
        ids = vocab_id[np.frombuffer(pos, np.int32).reshape(-1, k)]
        if k > 1 and first_repeat(ids, B) is not None:  # (the C parser refuses a duplicate unigram)
            return None
        explicit[k] = (ids, np.frombuffer(lp, F32), None if bw is None else np.frombuffer(bw, F32))
    ids1, lp1, _ = explicit[1]
    j = np.flatnonzero(ids1[:, 0] == index[UNK])
    unk_open = bool(len(j) and np.isfinite(lp1[j[0]]))
    return ArpaNgrams(vocab, use_n, explicit, unk_open, {k: len(explicit[k][1]) for k in explicit})


def _build(sections: dict[int, _Section], use_n: int, path: str) -> ArpaNgrams:
    """The n-grams of the validated sections (orders 1..use_n)."""
    # ---- vocabulary: the unigrams' words, and any word only a longer n-gram has (rare: SRILM and
    # KenLM list every word as a unigram), found while mapping the words to ids
    vocab = Vocabulary.build(sections[1].words[0] if use_n >= 1 and sections[1].words else ())
    all_ids: dict[int, list[np.ndarray]] = {}
    while True:
        index = vocab._index  # noqa: SLF001
        lookup = index.get
        missing: set[str] = set()
        for k in range(1, use_n + 1):
            sec = sections[k]
            cols = [np.fromiter(map(lookup, col, repeat(-1, sec.n)), np.int64, count=sec.n) for col in sec.words]
            for col, ids_c in zip(sec.words, cols):
                if (ids_c < 0).any():
                    missing.update(w for w, i in zip(col, ids_c.tolist()) if i < 0)
            all_ids[k] = cols
        if not missing:
            break
        vocab = Vocabulary.build(set(vocab.tokens) | missing)
    B = len(vocab)
    unk_open = False
    # ---- per-order id arrays and values (the top order's backoff weights are ignored)
    explicit: dict[int, tuple] = {}
    for k in range(1, use_n + 1):
        sec = sections[k]
        m = sec.n
        ids = np.empty((m, k), dtype=np.int64)
        for c in range(k):
            ids[:, c] = all_ids[k][c]
        lp = sec.lp
        lp32 = np.where(lp <= -99, -np.inf, lp).astype(F32)
        bw32 = np.where(sec.bw <= -99, -np.inf, sec.bw).astype(F32) if k < use_n else None
        explicit[k] = (ids, lp32, bw32)
        if k == 1 and UNK in index:
            j = np.flatnonzero(ids[:, 0] == index[UNK])
            unk_open = bool(len(j) and np.isfinite(lp32[j[0]]))
        later = first_repeat(ids, B)
        if later is not None:
            gram = " ".join(sec.words[c][later] for c in range(k))
            raise _err(path, sec.line_of(later), f"duplicate {k}-gram {gram!r}")
    return ArpaNgrams(vocab, use_n, explicit, unk_open, {k: sections[k].n for k in range(1, use_n + 1)})
