"""Rows of word ids: an (n, k) int64 array holds n n-grams of order k, ids < base, oldest first.
Sorting them, their distinct rows and their first repeat, by packing the columns into integer
keys (several times faster than ``np.unique(axis=0)``). Used by the model's table builder
(``model.ngram_tables``), the static mixture and the ARPA reader's duplicate check.
"""

from __future__ import annotations

import numpy as np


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


def _sorted_repeats(a: np.ndarray, base: int) -> tuple[np.ndarray, np.ndarray]:
    """(o, same): the stable permutation sorting the rows of ``a`` (at least 2) and, for each
    sorted row after the first, whether it equals the one before it."""
    keys = row_sort_keys(a, base)
    o = lex_order(keys)
    same = np.ones(len(a) - 1, bool)
    for key in keys:
        ks = key[o]
        same &= ks[1:] == ks[:-1]
    return o, same


def unique_rows(a: np.ndarray, base: int, *, return_inverse: bool = False):
    """``np.unique(a, axis=0)`` (the distinct rows, lexicographically sorted) for ids < base, 2-3x
    faster; with ``return_inverse``, (rows, inverse): ``rows[inverse[i]]`` is ``a[i]`` (int64)."""
    if len(a) < 2:
        return (a.copy(), np.zeros(len(a), np.int64)) if return_inverse else a.copy()
    o, same = _sorted_repeats(a, base)
    new = np.ones(len(a), bool)
    new[1:] = ~same
    rows = a[o[new]]
    if not return_inverse:
        return rows
    inverse = np.empty(len(a), np.int64)
    inverse[o] = np.cumsum(new) - 1
    return rows, inverse


def first_repeat(a: np.ndarray, base: int) -> int | None:
    """The smallest index i whose row equals an earlier row, or None."""
    if len(a) < 2:
        return None
    o, same = _sorted_repeats(a, base)
    if not same.any():
        return None
    return int(o[1:][same].min())  # stable order: the later of two equal rows comes second
