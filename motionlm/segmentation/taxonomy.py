"""The support-pose taxonomy: names built from the limbs in contact, in the order LF, RF, LH, RH.

The paper's Table I lists twelve families (a support pose needs at least one foot):
LF, RF, LFRF, LFLH, LFRH, RFLH, RFRH, LFRFLH, LFRFRH, LFLHRH, RFLHRH, LFRFLHRH.
Two more token classes are named the same way but are not Table I families (docs/segmentation.md,
"Token classes"):

- **hands only** (``LH``, ``RH``, ``LHRH``): a hand stand, a hang;
- **flight** (``NONE``, :data:`FLIGHT`): no limb in contact, the flight phase of a run or a jump.
  Its tokens are ``NONE_<k>``. A recording whose contacts the detector misses (a treadmill, a
  drifting floor, wrong units) shows up as flight too, which is why the plausibility report gives
  each motion's share of unsupported time.

:func:`support_class` names the class of a support pose, :func:`support_label` writes it for tables
(``LF-RF-RH``, ``NONE (flight)``).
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
#: the flight token class: no limb in contact (tokens ``NONE_<k>``); the same name as NO_SUPPORT
FLIGHT = NO_SUPPORT
#: the token classes of :func:`support_class`, and their Table I group labels
TOKEN_CLASSES: dict[str, str] = {"table1": "", "hands_only": "Hands only", "flight": "Flight (no support)"}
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


def support_class(support: str) -> str:
    """The token class of a support pose: 'table1' (one of the paper's twelve families, a foot in
    contact), 'hands_only' (LH, RH, LHRH) or 'flight' (NONE). Raises UnknownTokenError."""
    limbs = support_limbs(support)
    if not limbs:
        return "flight"
    return "table1" if limbs & {"LF", "RF"} else "hands_only"


def support_label(support: str) -> str:
    """A support pose as tables print it: limbs joined by '-' ('LF-RF-RH'), 'NONE (flight)' for no
    support, '' for the empty name of a total row.

    Good: support_label("NONE") == "NONE (flight)"
    Bad:  "-".join(s[i:i + 2] for i in range(0, len(s), 2))   # cuts 'NONE' into 'NO-NE'
    """
    if not support:
        return ""
    if support_class(support) == "flight":
        return f"{FLIGHT} (flight)"
    return "-".join(limb for limb in LIMBS if limb in support_limbs(support))
