"""SRILM's discounting methods (Discount.cc), vectorised over arrays of counts.

d(c) is the discount coefficient of a count c (explicit p = d(c) * c / total); ``lower_weight``
is the interpolation weight of the lower-order distribution. See shared/docs/srilm-compat.md,
section 3. ``estimate_discount`` also returns the lines ``ngram-count -debug 1`` prints.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from motionlm.errors import EstimationError

PROB_EPSILON = 3e-6
METHODS = ("gt", "wb", "kn", "ukn", "cdiscount", "addsmooth")
SRILM_NAMES = {"gt": "GoodTuring", "wb": "WittenBell", "kn": "ModKneserNey", "ukn": "KneserNey",
               "cdiscount": "ConstDiscount", "addsmooth": "AddSmooth"}
# methods whose lower-order weight is not zero, so that -interpolate changes the estimates
INTERPOLATING = ("wb", "kn", "ukn", "cdiscount")
DEFAULT_CDISCOUNT = 0.5  # -cdiscount D has no default in SRILM; ours for smoothing="cdiscount"
DEFAULT_ADDSMOOTH = 1.0  # -addsmooth delta: Laplace's add-one
DEFAULT_GTMIN = {1: 1, 2: 1, **{k: 2 for k in range(3, 10)}}
DEFAULT_GTMAX = {1: 1, **{k: 7 for k in range(2, 10)}}


def _g(x: float) -> str:
    """C++ ostream's default formatting of a double (6 significant digits)."""
    return f"{x:g}"


@dataclass(frozen=True)
class Discount:
    """The estimated discount of one order."""

    method: str
    order: int
    gtmin: int
    gtmax: int = 0  # GT: the effective maximum count after SRILM's lowering
    interpolate: bool = False
    coeffs: tuple[float, ...] = ()  # GT: d(c) for c = 0..gtmax
    d1: float = 0.0
    d2: float = 0.0
    d3: float = 0.0
    constant: float = 0.0  # cdiscount: D (clamped to [0, 1]); addsmooth: delta (>= 0)
    vocab_size: int = 0  # addsmooth: the number of event words (SRILM's Discount::vocabSize)
    log: tuple[str, ...] = field(default=(), compare=False)

    @property
    def nodiscount(self) -> bool:
        """SRILM's Discount::nodiscount(): GT with no coefficient and no cutoff (no retry rule)."""
        if self.method == "gt":
            return self.gtmin <= 1 and self.gtmax <= 0
        if self.method in ("kn", "ukn"):
            return self.gtmin <= 1 and self.d1 == 0 and self.d2 == 0 and self.d3 == 0
        if self.method in ("cdiscount", "addsmooth"):
            return self.gtmin <= 1 and self.constant == 0
        return False

    def discount(self, c: np.ndarray, total: np.ndarray, obs: np.ndarray) -> np.ndarray:
        c = np.asarray(c, dtype=np.float64)
        if self.method == "gt":
            table = np.asarray(self.coeffs if self.coeffs else (1.0,), dtype=np.float64)
            ci = np.clip(c, 0, len(table) - 1).astype(np.int64)
            d = np.where(c > self.gtmax, 1.0, table[ci])
        elif self.method == "wb":
            d = total / (total + obs)
        elif self.method == "kn":
            dd = np.where(c <= 1, self.d1, np.where(c == 2, self.d2, self.d3))
            with np.errstate(divide="ignore", invalid="ignore"):
                d = (c - dd) / c
        elif self.method == "ukn":
            with np.errstate(divide="ignore", invalid="ignore"):
                d = (c - self.d1) / c
        elif self.method == "cdiscount":
            with np.errstate(divide="ignore", invalid="ignore"):
                d = (c - self.constant) / c
        else:  # addsmooth: p = (c + delta) / (total + V * delta)
            with np.errstate(divide="ignore", invalid="ignore"):
                d = (1.0 + self.constant / c) / (1.0 + self.vocab_size * self.constant / np.asarray(total, dtype=np.float64))
        d = np.where(c < self.gtmin, 0.0, d)
        return np.where(c <= 0, 1.0, d)

    def lower_weight(self, total: np.ndarray, obs: np.ndarray, min2: np.ndarray, min3: np.ndarray) -> np.ndarray:
        if self.method == "wb":
            return obs / (total + obs)
        if self.method == "kn":
            return (self.d1 * (obs - min2) + self.d2 * (min2 - min3) + self.d3 * min3) / total
        if self.method == "ukn":
            return self.d1 * obs / total
        if self.method == "cdiscount":
            return self.constant * obs / total
        return np.zeros_like(np.asarray(total, dtype=np.float64))


def estimate_discount(method: str, order: int, counts: np.ndarray, *, gtmin: int, gtmax: int,
                      interpolate: bool, modified: bool, constant: float = 0.0, vocab_size: int = 0) -> Discount:
    """Estimate the discount of ``order`` from its counts (already KN-modified where ``modified``),
    the n-grams whose last word is a non-event excluded by the caller. ``constant``: the D of
    ``cdiscount`` or the delta of ``addsmooth`` (clamped as SRILM clamps them); ``vocab_size``:
    the number of event words, which additive smoothing spreads delta over.

    Raises EstimationError with SRILM's message (and its log lines in ``.log``) where SRILM fails.
    """
    log: list[str] = [f"using {SRILM_NAMES[method]} for {order}-grams"]
    if method == "wb":
        return Discount("wb", order, gtmin, interpolate=interpolate, log=tuple(log))
    if method == "cdiscount":
        return Discount("cdiscount", order, gtmin, interpolate=interpolate, constant=min(max(float(constant), 0.0), 1.0),
                        log=tuple(log))
    if method == "addsmooth":
        return Discount("addsmooth", order, gtmin, interpolate=interpolate, constant=max(float(constant), 0.0),
                        vocab_size=int(vocab_size), log=tuple(log))
    if method == "gt":
        pos = counts[(counts > 0) & (counts <= gtmax + 1)]
        n = np.bincount(pos, minlength=gtmax + 2)[: gtmax + 2]
        log.append(f"Good-Turing discounting {order}-grams")
        log.extend(f"GT-count [{i}] = {int(n[i])}" for i in range(gtmax + 2))
        mx = gtmax
        if n[1] == 0:
            log.append("warning: no singleton counts")
            mx = 0
        while mx > 0 and n[mx + 1] == 0:
            log.append(f"warning: count of count {mx + 1} is zero -- lowering maxcount")
            mx -= 1
        coeffs = [1.0] * (mx + 1)
        if mx <= 0:
            log.append("GT discounting disabled")
        else:
            common = (mx + 1) * float(n[mx + 1]) / float(n[1])
            for i in range(1, mx + 1):
                if n[i] == 0:
                    log.append(f"warning: count of count {i} is zero")
                    coeff = 1.0
                else:
                    c0 = (i + 1) * float(n[i + 1]) / (i * float(n[i]))
                    with np.errstate(divide="ignore", invalid="ignore"):
                        coeff = float(np.float64(c0 - common) / np.float64(1.0 - common))
                    if not np.isfinite(coeff) or coeff <= PROB_EPSILON or c0 > 1.0:
                        log.append(f"warning: discount coeff {i} is out of range: {_g(coeff)}")
                        coeff = 1.0
                coeffs[i] = coeff
        return Discount("gt", order, gtmin, gtmax=mx, coeffs=tuple(coeffs), interpolate=interpolate, log=tuple(log))
    # Kneser-Ney
    if modified:
        log.append(f"modifying {order}-gram counts for Kneser-Ney smoothing")
    log.append(f"Kneser-Ney smoothing {order}-grams")
    small = np.bincount(counts[(counts > 0) & (counts <= 4)], minlength=5)
    n1, n2, n3, n4 = (int(small[v]) for v in (1, 2, 3, 4))
    if method == "ukn":
        log += [f"n1 = {n1}", f"n2 = {n2}"]
        if n1 == 0 or n2 == 0:
            msg = "one of required KneserNey count-of-counts is zero"
            _fail(log, msg, order, f"n1 = {n1}, n2 = {n2}")
        d = n1 / (n1 + 2.0 * n2)
        log.append(f"D = {_g(d)}")
        return Discount("ukn", order, gtmin, interpolate=interpolate, d1=d, log=tuple(log))
    log += [f"n1 = {n1}", f"n2 = {n2}", f"n3 = {n3}", f"n4 = {n4}"]
    if n1 == 0 or n2 == 0 or n3 == 0 or n4 == 0:
        _fail(log, "one of required modified KneserNey count-of-counts is zero", order,
              f"n1 = {n1}, n2 = {n2}, n3 = {n3}, n4 = {n4}")
    y = n1 / (n1 + 2.0 * n2)
    d1 = 1 - 2 * y * n2 / n1
    d2 = 2 - 3 * y * n3 / n2
    d3 = 3 - 4 * y * n4 / n3
    log += [f"D1 = {_g(d1)}", f"D2 = {_g(d2)}", f"D3+ = {_g(d3)}"]
    if d1 < 0 or d2 < 0 or d3 < 0:
        _fail(log, "one of modified KneserNey discounts is negative", order,
              f"D1 = {_g(d1)}, D2 = {_g(d2)}, D3+ = {_g(d3)}")
    return Discount("kn", order, gtmin, interpolate=interpolate, d1=d1, d2=d2, d3=d3, log=tuple(log))


def _fail(log: list[str], msg: str, order: int, detail: str) -> None:
    log += [msg, f"error in discount estimator for order {order}"]
    err = EstimationError(f"{msg} (order {order}: {detail}); error in discount estimator for order {order}. "
                          f"Try another smoothing for order {order} (e.g. -wbdiscount{order}), a lower order, or more data")
    err.log = tuple(log)  # type: ignore[attr-defined]
    err.order = order  # type: ignore[attr-defined]
    err.srilm_message = msg  # type: ignore[attr-defined]
    raise err
