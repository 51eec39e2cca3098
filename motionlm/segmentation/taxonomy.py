"""The support-pose taxonomy: names built from the limbs in contact, in the order LF, RF, LH, RH.

The paper's Table I lists twelve families (a support pose needs at least one foot):
LF, RF, LFRF, LFLH, LFRH, RFLH, RFRH, LFRFLH, LFRFRH, LFLHRH, RFLHRH, LFRFLHRH.
Hands-only supports (LH, RH, LHRH) and no support ("flight", the empty name ``NONE``) are named the
same way but are not Table I families.
"""

from __future__ import annotations

import re
from typing import Iterable

from motionlm.errors import UnknownTokenError
from motionlm.motion.record import LIMBS
from motionlm.paper import PAPER_TABLE1, PAPER_TOTALS  # noqa: F401  (re-exported: the paper's Table I, motionlm/paper.py)

SUPPORT_POSES: tuple[str, ...] = (
    "LF", "RF", "LFRF",
    "LFLH", "LFRH", "RFLH", "RFRH",
    "LFRFLH", "LFRFRH",
    "LFLHRH", "RFLHRH",
    "LFRFLHRH",
)

#: Table I grouping: family label -> support poses, in the paper's row order.
TABLE1_GROUPS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("1Foot", ("RF", "LF")),
    ("2Feet", ("LFRF",)),
    ("1Foot-1Hand", ("LFLH", "LFRH", "RFLH", "RFRH")),
    ("2Feet-1Hand", ("LFRFLH", "LFRFRH")),
    ("1Foot-2Hands", ("LFLHRH", "RFLHRH")),
    ("2Feet-2Hands", ("LFRFLHRH",)),
)

NO_SUPPORT = "NONE"
_TOKEN_RE = re.compile(r"^(?P<support>(?:LF)?(?:RF)?(?:LH)?(?:RH)?|NONE)_(?P<k>\d+)$")


def support_name(limbs_in_contact: Iterable[str]) -> str:
    """'LFRH' for {'RH', 'LF'}; 'NONE' for no contact."""
    s = set(limbs_in_contact)
    unknown = s - set(LIMBS)
    if unknown:
        raise UnknownTokenError(f"unknown limb(s) {sorted(unknown)}; limbs are {LIMBS}")
    name = "".join(limb for limb in LIMBS if limb in s)
    return name or NO_SUPPORT


def support_limbs(support: str) -> frozenset[str]:
    """{'LF', 'RH'} for 'LFRH'; the empty set for 'NONE'."""
    if support == NO_SUPPORT:
        return frozenset()
    limbs = [support[i:i + 2] for i in range(0, len(support), 2)]
    if "".join(limbs) != support or any(limb not in LIMBS for limb in limbs) or support_name(limbs) != support:
        raise UnknownTokenError(f"{support!r} is not a support-pose name (limbs in the order {LIMBS})")
    return frozenset(limbs)


def token_support(token: str) -> str:
    """The support pose of a shape-pose token: 'LFRF' for 'LFRF_3'."""
    m = _TOKEN_RE.match(token)
    if not m or not m.group("support"):
        raise UnknownTokenError(f"{token!r} is not a shape-pose token of the form <support>_<k>, e.g. LFRF_1")
    return m.group("support")


def mirror_support(support: str) -> str:
    """Left/right mirror: 'LFRH' -> 'RFLH'."""
    swap = {"LF": "RF", "RF": "LF", "LH": "RH", "RH": "LH"}
    return support_name(swap[limb] for limb in support_limbs(support))
