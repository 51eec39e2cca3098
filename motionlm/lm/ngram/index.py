"""A vectorised hash index over one order's sorted n-gram keys (``parent_row * B + word``).

Scoring a text looks up every n-gram of the text once per order; a sorted binary search costs a
sort of the needles plus ~log2(n) cache misses per needle, this index about one probe. It is an
open-addressing table (linear probing, load <= 1/4) holding row numbers only: a probe reads the
row and checks the key in the sorted key array itself, so it adds 16-32 bytes per n-gram and is
built in one vectorised pass (slots in hash order: linear probing's positions are a cumulative
maximum), 0.1-0.3 s per million keys on the 2-core development VM.
"""

from __future__ import annotations

import numpy as np

_HASH_MULT = np.uint64(0x9E3779B97F4A7C15)  # Fibonacci hashing: 2^64 / golden ratio
_MAX_PROBE_ROUNDS = 3  # needles still unresolved after this many probes go to a binary search


class KeyIndex:
    """key -> row for a sorted int64 key array (rows are positions in that array)."""

    __slots__ = ("_keys", "_table", "_shift")

    def __init__(self, keys: np.ndarray) -> None:
        keys = np.ascontiguousarray(keys, dtype=np.int64)
        n = len(keys)
        bits = max(3, (4 * n - 1).bit_length())  # >= 4n slots
        self._keys = keys
        self._shift = np.uint64(64 - bits)
        home = self._home(keys)
        order = np.argsort(home)  # any order among equal home slots gives a valid table
        h = home[order]
        ranks = np.arange(n, dtype=np.int64)
        # inserting in home-slot order, key i lands at max(home_i, position_{i-1} + 1)
        pos = ranks + np.maximum.accumulate(h - ranks) if n else ranks
        size = max(1 << bits, int(pos[-1]) + 1 if n else 0) + 1  # the last slot stays empty
        table = np.full(size, -1, dtype=np.int32 if n < 2**31 else np.int64)
        table[pos] = order
        self._table = table

    @classmethod
    def from_parts(cls, keys: np.ndarray, table: np.ndarray, shift: int) -> "KeyIndex":
        """The index of ``keys`` from its stored ``parts()`` (the binary model file), not rebuilt."""
        self = cls.__new__(cls)
        self._keys, self._table, self._shift = keys, table, np.uint64(shift)
        return self

    @property
    def keys(self) -> np.ndarray:
        """The sorted int64 key array (contiguous) the rows index."""
        return self._keys

    def parts(self) -> tuple[np.ndarray, int]:
        """(slot table, hash shift): what :meth:`from_parts` needs besides the keys."""
        return self._table, int(self._shift)

    def _home(self, q: np.ndarray) -> np.ndarray:
        return ((q.view(np.uint64) * _HASH_MULT) >> self._shift).view(np.int64)  # < 2^bits: no sign

    def rows(self, q: np.ndarray) -> np.ndarray:
        """The row of every needle in ``q`` (int64), -1 where it is not a key. Needles < 0 (no
        usable context) never match: keys are >= 0; probing them costs no more than sorting them out."""
        q = np.ascontiguousarray(q, dtype=np.int64)
        keys, table = self._keys, self._table
        if len(keys) == 0:
            return np.full(len(q), -1, dtype=np.int64)
        slot = self._home(q)
        r = table.take(slot)
        occupied = r >= 0
        hit = keys.take(r) == q  # r == -1 reads the last key; masked next
        hit &= occupied
        res = r.astype(np.int64)  # r where hit, else -1, without a branch per element
        res += 1
        res *= hit
        res -= 1
        todo = np.flatnonzero(occupied & ~hit)  # a key in the home slot, but another one: probe on
        for _ in range(_MAX_PROBE_ROUNDS - 1):
            if not len(todo):
                break
            st = slot.take(todo) + 1
            slot[todo] = st
            r = table.take(st)
            occupied = r >= 0
            hit = (keys.take(r) == q.take(todo)) & occupied
            res[todo[hit]] = r[hit]
            todo = todo[occupied & ~hit]
        else:
            if len(todo):  # long probe runs are rare: a binary search on the few left
                qt = q[todo]
                pos = np.minimum(np.searchsorted(keys, qt), len(keys) - 1)
                res[todo] = np.where(keys[pos] == qt, pos, -1)
        return res
