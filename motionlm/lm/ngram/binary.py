"""A binary n-gram model file: the model's tables as raw arrays, memory-mapped on load.

Loading an ARPA file means parsing text and building the tables (``model.ngram_tables``) and the
scoring hash indexes (``index.py``); this file stores all of them as they are in memory, so
:func:`read_binary` only maps the file and wraps the arrays (a few milliseconds at any size; the
pages are read when scoring first touches them). ``motionlm-ngram -lm FILE`` reads either kind,
``-write-bin FILE`` writes one, and :func:`load_model` with a ``cache_dir`` keeps one per ARPA
file, keyed and checked by the SHA-256 of the file's bytes (a changed ARPA file gets a new entry).

Layout (little-endian, version 1)::

    b"MLMNGRAM" | uint32 version | uint32 0 | uint64 header length H | H bytes of JSON header
    | padding to 64 | array 0 | padding to 64 | array 1 | ...

The JSON header holds ``order``, ``file_counts``, ``source_sha256`` (the
ARPA file it was made from, or null), ``vocab`` ([offset, bytes]: the tokens joined by ``\\n``,
UTF-8; an ARPA word never holds a newline), ``shifts`` (each hash index's shift) and ``arrays``
({name: [offset, dtype, shape]}): per order k the table's ``t{k}.keys``, ``.logp``, ``.has``,
``.bow``, ``.node``, ``.suffix``; for k < order the follower spans ``s{k}.bounds``, ``s{k}.rel``;
the scoring tables ``f{k}.bow`` and, for k >= 2, ``f{k}.table``, ``f{k}.lp``. Every offset, size,
dtype and length is checked on load; a damaged or foreign file raises ArpaFormatError (the
error of a malformed model file) naming the file and what is wrong, never a numpy error.
The arrays come back read-only: a model read from a binary file is never changed in place
(pruning and mixing copy the values they change).
"""

from __future__ import annotations

import hashlib
import json
import mmap
import os
import struct
from pathlib import Path

import numpy as np

from motionlm._io import atomic_write_bytes, input_name
from motionlm.errors import ArpaFormatError
from motionlm.lm.ngram.index import KeyIndex
from motionlm.lm.ngram.model import NgramLM, OrderTable
from motionlm.lm.scoring import Vocabulary

MAGIC = b"MLMNGRAM"
VERSION = 1
_PRELUDE = struct.Struct("<8sIIQ")  # magic, version, reserved, header length
_ALIGN = 64
_DTYPES = {"<i8", "<i4", "<f4", "|b1"}
_TABLE_FIELDS = ("keys", "logp", "has", "bow", "node", "suffix")


def is_binary(path: str | os.PathLike) -> bool:
    """Whether ``path`` (not ``-``) starts with the binary model file's magic bytes."""
    if isinstance(path, str) and path == "-":
        return False
    try:
        with open(path, "rb") as fh:
            return fh.read(len(MAGIC)) == MAGIC
    except OSError:
        return False  # the ARPA reader reports a missing file or a folder in its own words


def _model_arrays(lm: NgramLM) -> tuple[dict[str, np.ndarray], dict[str, int]]:
    arrays: dict[str, np.ndarray] = {}
    shifts: dict[str, int] = {}
    for k in range(1, lm.order + 1):
        tab = lm.tables[k]
        for f in _TABLE_FIELDS:
            arrays[f"t{k}.{f}"] = getattr(tab, f)
        if k < lm.order:
            arrays[f"s{k}.bounds"] = np.append(lm._fstart[k], lm._fend[k][-1:])  # noqa: SLF001
            arrays[f"s{k}.rel"] = lm._rel[k]  # noqa: SLF001
        index, lp, bow = lm._fast_tables(k)  # noqa: SLF001 - built here once, stored for every load
        arrays[f"f{k}.bow"] = bow
        if k >= 2:
            table, shift = index.parts()
            arrays[f"f{k}.table"], arrays[f"f{k}.lp"] = table, lp
            shifts[str(k)] = shift
    return arrays, shifts


def binary_bytes(lm: NgramLM, *, source_sha256: str | None = None) -> bytes:
    """The binary model file of ``lm`` (see the module doc); equal models give equal bytes."""
    arrays, shifts = _model_arrays(lm)
    if any("\n" in t for t in lm.vocab.tokens):
        raise ArpaFormatError("a word holds a newline: such a model has no binary (nor ARPA) file")
    vocab = "\n".join(lm.vocab.tokens).encode("utf-8")
    blobs: list[tuple[str, np.ndarray]] = [(n, np.ascontiguousarray(a)) for n, a in arrays.items()]
    # offsets depend on the header's length, which depends on the offsets: lay out the data
    # relative to the data start, then fix the start at a bound the header cannot pass
    rel, pos = {}, len(vocab)
    for name, a in blobs:
        pos = -(-pos // _ALIGN) * _ALIGN
        rel[name] = pos
        pos += a.nbytes
    header = {"format": "motionlm n-gram model", "version": VERSION, "order": lm.order,
              "file_counts": {str(k): int(v) for k, v in lm.file_counts.items()},
              "source_sha256": source_sha256, "shifts": shifts, "vocab": [0, len(vocab)],
              "arrays": {n: [rel[n], a.dtype.str, list(a.shape)] for n, a in blobs}}
    probe = json.dumps(header, sort_keys=True).encode()
    start = -(-(_PRELUDE.size + len(probe) + 16 * (len(blobs) + 1)) // _ALIGN) * _ALIGN
    header["vocab"][0] = start
    for n, _ in blobs:
        header["arrays"][n][0] += start
    head = json.dumps(header, sort_keys=True).encode()
    assert _PRELUDE.size + len(head) <= start  # each offset grew by < 16 characters
    out = bytearray(start + pos)
    out[:_PRELUDE.size] = _PRELUDE.pack(MAGIC, VERSION, 0, len(head))
    out[_PRELUDE.size:_PRELUDE.size + len(head)] = head
    out[start:start + len(vocab)] = vocab
    for name, a in blobs:
        o = start + rel[name]
        out[o:o + a.nbytes] = a.tobytes()
    return bytes(out)


def write_binary(lm: NgramLM, path: str | os.PathLike, *, source_sha256: str | None = None) -> Path:
    """Write ``lm`` as a binary model file, atomically (``motionlm-ngram -write-bin``)."""
    return atomic_write_bytes(path, binary_bytes(lm, source_sha256=source_sha256))


def _bad(name: str, what: str) -> ArpaFormatError:
    return ArpaFormatError(f"{name}: {what}; expected a binary model file written by motionlm-ngram -write-bin "
                           f"(version {VERSION}): write it again from the ARPA file")


def read_binary(path: str | os.PathLike, *, unk: bool | None = None, expect_sha256: str | None = None) -> NgramLM:
    """The model of a binary model file, its arrays memory-mapped read-only.

    unk: open vocabulary; None: open when the model gives ``<unk>`` a probability (the rule of
    ``NgramLM.read_arpa``). expect_sha256: the source ARPA hash the file must record (the cache's
    check). Raises ArpaFormatError for a file that is not one, damaged, truncated or of another
    version, naming the file."""
    name = input_name(path)
    try:
        with open(path, "rb") as fh:
            size = os.fstat(fh.fileno()).st_size
            if size < _PRELUDE.size:
                raise _bad(name, f"{size} bytes, too short for a binary model file")
            mm = mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ)
    except FileNotFoundError:
        raise ArpaFormatError(f"{name}: no such file (give an ARPA or binary model file)") from None
    except IsADirectoryError:
        raise ArpaFormatError(f"{name}: is a directory, expected a model file") from None
    magic, version, _, hlen = _PRELUDE.unpack_from(mm, 0)
    if magic != MAGIC:
        raise _bad(name, "no binary model file magic bytes")
    if version != VERSION:
        raise _bad(name, f"format version {version}")
    if _PRELUDE.size + hlen > size:
        raise _bad(name, "truncated header")
    try:
        h = json.loads(bytes(mm[_PRELUDE.size:_PRELUDE.size + hlen]))
        order = int(h["order"])
        arrays_meta = h["arrays"]
        voff, vlen = (int(x) for x in h["vocab"])
        counts = {int(k): int(v) for k, v in h["file_counts"].items()}
        shifts = {int(k): int(v) for k, v in h["shifts"].items()}
        source = h["source_sha256"]
    except (ValueError, KeyError, TypeError) as e:
        raise _bad(name, f"unreadable header ({e})") from None
    if expect_sha256 is not None and source != expect_sha256:
        raise _bad(name, "made from another ARPA file (its source hash differs)")
    if not 1 <= order <= 9 or not 0 <= voff <= size - vlen:
        raise _bad(name, "header values out of range")

    def arr(key: str) -> np.ndarray:
        try:
            off, dt, shape = arrays_meta[key]
            off, shape = int(off), tuple(int(x) for x in shape)
        except (KeyError, ValueError, TypeError):
            raise _bad(name, f"no array {key!r}") from None
        if dt not in _DTYPES or len(shape) != 1 or shape[0] < 0:
            raise _bad(name, f"array {key!r}: dtype {dt!r}, shape {shape}")
        nbytes = shape[0] * np.dtype(dt).itemsize
        if off < 0 or off + nbytes > size:
            raise _bad(name, f"array {key!r} runs past the end of the file (truncated?)")
        return np.frombuffer(mm, dtype=dt, count=shape[0], offset=off)

    try:
        tokens = bytes(mm[voff:voff + vlen]).decode("utf-8").split("\n")
        vocab = Vocabulary(tokens)
    except (UnicodeDecodeError, ValueError) as e:
        raise _bad(name, f"bad vocabulary ({e})") from None
    B = len(vocab)
    tables, spans, fast = [OrderTable.root()], {}, {}
    for k in range(1, order + 1):
        t = OrderTable(*(arr(f"t{k}.{f}") for f in _TABLE_FIELDS))
        n = len(t.keys)
        if any(len(getattr(t, f)) != n for f in _TABLE_FIELDS) or (k == 1 and n != B):
            raise _bad(name, f"order {k}: arrays of different lengths")
        tables.append(t)
        bow = arr(f"f{k}.bow")
        if k >= 2:
            table, lp = arr(f"f{k}.table"), arr(f"f{k}.lp")
            if k not in shifts or len(lp) != n + 1 or len(table) < n:
                raise _bad(name, f"order {k}: bad scoring tables")
            fast[k] = (KeyIndex.from_parts(t.keys, table, shifts[k]), lp, bow)
        else:
            fast[k] = (None, None, bow)
        if len(bow) != (n + 1 if k < order else 1):
            raise _bad(name, f"order {k}: bad scoring tables")
    for k in range(1, order):
        bounds, rel = arr(f"s{k}.bounds"), arr(f"s{k}.rel")
        if len(bounds) != len(tables[k].keys) + 1 or len(rel) != len(tables[k].keys):
            raise _bad(name, f"order {k}: bad follower spans")
        spans[k] = (bounds, rel)
    if unk is None:
        u = vocab.unk_id
        unk = bool(tables[1].has[u] and np.isfinite(tables[1].logp[u]))
    return NgramLM(vocab, order, tables, unk=unk, file_counts=counts, _precomputed=(spans, fast))


def truncate(lm: NgramLM, order: int) -> NgramLM:
    """``lm`` scored at a lower ``order``, as ``ngram -order`` reads an ARPA file: the model of its
    n-grams up to ``order`` (the top order's backoff weights dropped)."""
    if order >= lm.order:
        return lm
    explicit = {}
    for k in range(1, order + 1):
        ids, lp, bow = lm.ngrams(k)
        explicit[k] = (ids, lp, bow if k < order else None)
    return NgramLM.from_ngrams(lm.vocab, order, explicit, unk=lm.open_vocabulary,
                               file_counts={k: lm.file_counts.get(k, 0) for k in range(1, order + 1)})


def file_sha256(path: str | os.PathLike) -> str:
    """SHA-256 (hex) of a file's bytes as stored (a gzip file's compressed bytes)."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        while chunk := fh.read(1 << 22):
            h.update(chunk)
    return h.hexdigest()


def load_model(path: str | os.PathLike, order: int | None = None, *, unk: bool | None = None,
               cache_dir: str | os.PathLike | None = None) -> NgramLM:
    """The model of an ARPA or binary model file (told apart by the magic bytes), as
    ``motionlm-ngram -lm`` reads it. ``order``/``unk``: as :meth:`NgramLM.read_arpa` (a binary
    file of a higher order is truncated, :func:`truncate`).

    cache_dir: for an ARPA file (not ``-``), keep its binary model there, named and checked by
    the SHA-256 of the ARPA bytes and the order read; the first load writes it, later loads map
    it. A cache entry that does not read back is rewritten. Raises ArpaFormatError naming the file.

    Good: load_model("lm.arpa", 3, cache_dir="~/.cache/motionlm")   # 2nd load maps lm.arpa's binary
    Bad:  load_model("lm.arpa.bin", 3) after editing lm.arpa      # -write-bin files are not re-checked
    """
    if is_binary(path):
        lm = read_binary(path, unk=unk)
        return truncate(lm, int(order)) if order is not None else lm
    if cache_dir is None or (isinstance(path, str) and path == "-"):
        return NgramLM.read_arpa(path, order, unk=unk)
    try:
        digest = file_sha256(path)
    except OSError:
        return NgramLM.read_arpa(path, order, unk=unk)  # its own message for a missing file
    entry = Path(os.path.expanduser(cache_dir)) / f"{digest[:40]}-o{order or 0}.mlmbin"
    if entry.is_file():
        try:
            return read_binary(entry, unk=unk, expect_sha256=digest)
        except ArpaFormatError:
            pass  # damaged or stale: rebuilt below
    lm = NgramLM.read_arpa(path, order, unk=unk)
    try:
        write_binary(lm, entry, source_sha256=digest)
    except OSError:
        pass  # a read-only or full cache folder costs speed only
    return lm


__all__ = ["MAGIC", "binary_bytes", "file_sha256", "is_binary", "load_model", "read_binary", "truncate", "write_binary"]
