"""The marker sets recognised by their names, so that their TRC and C3D files need no marker map.

A marker file is read through **roles** (``L.Heel``, ``R.Toe``, ``L.Wrist``, ``L.ASIS``, ...; see
:data:`ROLES`): the Motion's points are built from the markers that fill them (``read_trc``).
Each :class:`MarkerSet` lists, per role, its candidate marker names; the first candidate present
in the file fills the role. A candidate ``"A+B"`` is the midpoint of markers ``A`` and ``B`` (the
two wrist markers of Plug-in Gait, ``LWRA+LWRB``), present only when both are.

| set (``meta["marker_set"]``) | where it comes from                                   | hands |
|------------------------------|-------------------------------------------------------|-------|
| ``opensim-rajagopal``        | OpenSim Rajagopal pipeline ExpData (``R.Heel``, ``R.MT5``, ``R.Wrist``, ``S2``) | yes |
| ``opensim-gait2392``         | OpenSim Gait2392 / Hamner (``R.Toe.Tip``, ``R.Wrist.Lat``, ``R.Acromium``, ``V.Sacral``) | yes |
| ``opensim-gait2354``         | OpenSim Gait2354: the Gait2392 names without the arms  | no    |
| ``vicon-plug-in-gait``       | Vicon Plug-in Gait full body (``LASI``, ``LWRA/LWRB``, ``LELB``, ``LFIN``) | yes |
| ``kit-mmm``                  | KIT Whole-Body / MMM marker set (``LWTS/LWPS``, ``LAEL``, ``LMT5``) | yes |
| ``cmu``                      | CMU Graphics Lab (``LFWT/LBWT`` waist, ``LWRA/LWRB``)  | yes   |
| ``vicon-plug-in-gait-lower-body`` | Plug-in Gait lower body (no arm markers)          | no    |

Names match **case-insensitively**, ignoring ``.``, ``_``, ``-`` and spaces, after stripping a
subject prefix (``"Sub01:LASI"`` -> ``LASI``, as Vicon Nexus and the CMU C3D files write them). An
exact name beats a normalised match; two file markers with the same normalised name for a role
(two subjects in one file) make that role ambiguous and the reader asks for a ``markers=`` map.

Which set: :func:`identify_marker_set` scores each set by (all its required roles filled, the
number of roles its names match, ambiguous ones included); the highest score wins, ties go to the earlier set in
:data:`MARKER_SETS` (the table order above). Sets without hands (``hands=False``) need only the
feet and the pelvis; the reader then has no wrist to build a hand from (see ``read_trc``:
``meta["hands_tracked"] = False``). A full-body set beats a lower-body one whenever the file has
its wrist markers.
"""

from __future__ import annotations

import difflib
import re
from dataclasses import dataclass, field
from typing import Iterable, Mapping, Sequence

#: Every role a marker can fill; the reader's points, CoM and skeleton are built from these.
ROLES: tuple[str, ...] = (
    "L.Heel", "R.Heel", "L.Toe", "R.Toe", "L.MT5", "R.MT5", "L.Ankle", "R.Ankle", "L.Knee", "R.Knee",
    "L.Wrist", "R.Wrist", "L.Elbow", "R.Elbow", "L.Shoulder", "R.Shoulder",
    "L.ASIS", "R.ASIS", "L.PSIS", "R.PSIS",
)
#: The roles every file needs: the feet and the front of the pelvis.
BODY_ROLES: tuple[str, ...] = ("L.Heel", "R.Heel", "L.Toe", "R.Toe", "L.ASIS", "R.ASIS")
#: The roles a set with hands needs besides BODY_ROLES.
HAND_ROLES: tuple[str, ...] = ("L.Wrist", "R.Wrist")
#: The roles a full-body file needs (BODY_ROLES + HAND_ROLES), in the historical order.
REQUIRED_ROLES: tuple[str, ...] = ("L.Heel", "R.Heel", "L.Toe", "R.Toe", "L.Wrist", "R.Wrist", "L.ASIS", "R.ASIS")
#: The roles dropped when a file is read without hands (``hands_tracked=False``).
ARM_ROLES: tuple[str, ...] = ("L.Wrist", "R.Wrist", "L.Elbow", "R.Elbow")

_SEPARATORS = re.compile(r"[\s._\-]+")


def strip_prefix(name: str) -> str:
    """A marker name without its subject prefix: ``"Sub01:LASI"`` -> ``"LASI"`` (the last ``:`` part)."""
    return name.rsplit(":", 1)[-1]


def normalise(name: str) -> str:
    """The key names are matched by: prefix stripped, upper case, no ``.``/``_``/``-``/spaces."""
    return _SEPARATORS.sub("", strip_prefix(name)).upper()


@dataclass(frozen=True, kw_only=True)
class MarkerSet:
    """A marker set: its name, a one-line description, and per role the candidate marker names.

    roles: role -> candidates, the first present in a file wins; ``"A+B"`` is the midpoint of A
    and B. hands: whether the set has wrist markers (False: the feet and pelvis suffice).
    """

    name: str
    description: str
    roles: Mapping[str, tuple[str, ...]]
    hands: bool = True

    @property
    def required_roles(self) -> tuple[str, ...]:
        return REQUIRED_ROLES if self.hands else BODY_ROLES


def _sided(table: Mapping[str, Sequence[str]]) -> dict[str, tuple[str, ...]]:
    """Expand ``{"Heel": ["{s}.Heel"]}`` into ``{"L.Heel": ("L.Heel",), "R.Heel": ("R.Heel",)}``."""
    return {f"{s}.{what}": tuple(c.format(s=s) for c in cands) for what, cands in table.items() for s in "LR"}


_GAIT2392_LEGS = {
    "Heel": ["{s}.Heel"], "Toe": ["{s}.Toe.Tip"], "MT5": ["{s}.Toe.Lat"], "Ankle": ["{s}.Ankle.Lat"],
    "Knee": ["{s}.Knee.Lat"], "Shoulder": ["{s}.Acromium", "{s}.Acromion"], "ASIS": ["{s}.ASIS"],
    "PSIS": ["{s}.PSIS", "V.Sacral"],  # one sacral marker stands for both PSIS
}
_PIG_LEGS = {
    "Heel": ["{s}HEE"], "Toe": ["{s}TOE"], "MT5": ["{s}MT5"], "Ankle": ["{s}ANK"], "Knee": ["{s}KNE"],
    "ASIS": ["{s}ASI"], "PSIS": ["{s}PSI", "SACR"],
}

#: The recognised marker sets, in tie-breaking order (module docstring).
MARKER_SETS: tuple[MarkerSet, ...] = (
    MarkerSet(name="opensim-rajagopal", description="OpenSim Rajagopal pipeline (R.Heel, R.MT5, R.Wrist, S2)",
              roles=_sided({"Heel": ["{s}.Heel"], "Toe": ["{s}.Toe"], "MT5": ["{s}.MT5"], "Ankle": ["{s}.Ankle"],
                            "Knee": ["{s}.Knee"], "Wrist": ["{s}.Wrist"], "Elbow": ["{s}.Elbow"],
                            "Shoulder": ["{s}.Shoulder"], "ASIS": ["{s}.ASIS"], "PSIS": ["{s}.PSIS"]})),
    MarkerSet(name="opensim-gait2392", description="OpenSim Gait2392 (R.Toe.Tip, R.Wrist.Lat/Med, R.Acromium, V.Sacral)",
              roles=_sided({**_GAIT2392_LEGS, "Wrist": ["{s}.Wrist.Lat+{s}.Wrist.Med", "{s}.Wrist.Lat", "{s}.Wrist.Med", "{s}.Wrist"],
                            "Elbow": ["{s}.Elbow", "{s}.Elbow.Lat"]})),
    MarkerSet(name="opensim-gait2354", description="OpenSim Gait2354 lower body (Gait2392 names, no arms)",
              roles=_sided(_GAIT2392_LEGS), hands=False),
    MarkerSet(name="vicon-plug-in-gait", description="Vicon Plug-in Gait full body (LASI, LWRA/LWRB, LELB, LSHO)",
              roles=_sided({**_PIG_LEGS, "Wrist": ["{s}WRA+{s}WRB", "{s}WRA", "{s}WRB"], "Elbow": ["{s}ELB"],
                            "Shoulder": ["{s}SHO"]})),
    MarkerSet(name="kit-mmm", description="KIT Whole-Body Human Motion Database / MMM (LWTS/LWPS, LAEL, LMT5)",
              roles=_sided({**_PIG_LEGS, "Wrist": ["{s}WTS+{s}WPS", "{s}WTS", "{s}WPS"], "Elbow": ["{s}AEL", "{s}AOL"],
                            "Shoulder": ["{s}SHO"]})),
    MarkerSet(name="cmu", description="CMU Graphics Lab (LFWT/LBWT waist, LWRA/LWRB; often 'Subject:LFWT')",
              roles=_sided({**_PIG_LEGS, "ASIS": ["{s}FWT"], "PSIS": ["{s}BWT"], "Wrist": ["{s}WRA+{s}WRB", "{s}WRA", "{s}WRB"],
                            "Elbow": ["{s}ELB"], "Shoulder": ["{s}SHO"]})),
    MarkerSet(name="vicon-plug-in-gait-lower-body", description="Vicon Plug-in Gait lower body (no arm markers)",
              roles=_sided(_PIG_LEGS), hands=False),
)
MARKER_SET_NAMES: tuple[str, ...] = tuple(s.name for s in MARKER_SETS)


class MarkerIndex:
    """The file's marker names, looked up exactly, then case-insensitively, then normalised."""

    def __init__(self, names: Iterable[str]) -> None:
        self.names = list(names)
        self._exact = set(self.names)
        self._keys: dict[str, list[str]] = {}
        for n in self.names:
            self._keys.setdefault(normalise(n), []).append(n)

    def find(self, candidate: str) -> list[str]:
        """The file names a single candidate name matches: [] (absent), [name], or several (ambiguous)."""
        if candidate in self._exact:
            return [candidate]
        return list(self._keys.get(normalise(candidate), []))

    def closest(self, role: str, candidates: Sequence[str], n: int = 3) -> list[str]:
        """Up to n file names closest to a role: names holding the role's word on its side first
        (``LeftHeelMarker`` for ``L.Heel``), then difflib matches to the candidates' normalised names."""
        side, word = role.split(".", 1)
        word = word.upper()
        other = "R" if side == "L" else "L"
        hits: list[str] = []
        for key, names in self._keys.items():
            on_side = key.startswith(side) or ("LEFT" if side == "L" else "RIGHT") in key
            wrong_side = key.startswith(other) and not on_side
            if word in key and not wrong_side:
                hits += [nm for nm in names if nm not in hits]
        keys = list(self._keys)
        for c in candidates:
            for part in c.split("+"):
                for k in difflib.get_close_matches(normalise(part), keys, n=n, cutoff=0.6):
                    hits += [nm for nm in self._keys[k] if nm not in hits]
        return hits[:n]


@dataclass(frozen=True, kw_only=True)
class RoleMatch:
    """How one role was filled: the candidate used and the file markers it averages (1 or 2)."""

    candidate: str
    markers: tuple[str, ...]


@dataclass(frozen=True, kw_only=True)
class MarkerSetMatch:
    """The outcome of :func:`identify_marker_set`.

    name: the set's name; roles: role -> the file markers that fill it (1 name, or 2 to average);
    missing: the set's required roles that no marker fills; ambiguous: role -> the several file
    markers one candidate matched (a role listed there is not in ``roles``); score: what ranked it.
    """

    name: str
    roles: Mapping[str, tuple[str, ...]]
    missing: tuple[str, ...]
    ambiguous: Mapping[str, tuple[str, ...]] = field(default_factory=dict)
    hands: bool = True
    score: tuple[int, int] = (0, 0)

    @property
    def complete(self) -> bool:
        return not self.missing and not self.ambiguous


def match_role(index: MarkerIndex, candidates: Sequence[str]) -> tuple[RoleMatch | None, tuple[str, ...]]:
    """The first candidate present in the file: (match, ()) / (None, ambiguous names) / (None, ())."""
    for cand in candidates:
        found: list[str] = []
        for part in cand.split("+"):
            hits = index.find(part.strip())
            if len(hits) > 1:
                return None, tuple(hits)
            if not hits:
                break
            found.append(hits[0])
        else:
            return RoleMatch(candidate=cand, markers=tuple(found)), ()
    return None, ()


def match_marker_set(index: MarkerIndex, mset: MarkerSet, overrides: Mapping[str, tuple[str, ...]] | None = None,
                     *, hands: bool | None = None) -> MarkerSetMatch:
    """Fill the roles of one set from the file's markers.

    overrides: role -> candidates, tried instead of the set's own. hands: None (the set decides;
    a wrist role in ``overrides`` means hands), True (wrists required), False (wrists and elbows
    ignored, even where the file has them).
    """
    overrides = overrides or {}
    if hands is None:
        hands = mset.hands or any(r in overrides for r in HAND_ROLES)
    roles: dict[str, tuple[str, ...]] = {}
    ambiguous: dict[str, tuple[str, ...]] = {}
    for role in ROLES:
        if not hands and role in ARM_ROLES:
            continue
        hit, amb = match_role(index, overrides.get(role, mset.roles.get(role, ())))
        if hit is not None:
            roles[role] = hit.markers
        elif amb:
            ambiguous[role] = amb
    required = REQUIRED_ROLES if hands else BODY_ROLES
    missing = tuple(r for r in required if r not in roles and r not in ambiguous)
    score = (int(not missing and not ambiguous), len(roles) + len(ambiguous))
    return MarkerSetMatch(name=mset.name, roles=roles, missing=missing, ambiguous=ambiguous, hands=hands, score=score)


def rank_marker_sets(names: Iterable[str], overrides: Mapping[str, tuple[str, ...]] | None = None,
                     *, hands: bool | None = None) -> list[MarkerSetMatch]:
    """Every set's match for these file marker names, best first (module docstring: the rule)."""
    index = MarkerIndex(names)
    matches = [match_marker_set(index, s, overrides, hands=hands) for s in MARKER_SETS]
    order = sorted(range(len(matches)), key=lambda i: (-matches[i].score[0], -matches[i].score[1], i))
    return [matches[i] for i in order]


def identify_marker_set(names: Iterable[str]) -> MarkerSetMatch:
    """The marker set these file marker names belong to, with its roles filled.

    Good: identify_marker_set(["Sub:LASI", "Sub:RASI", "Sub:LHEE", ...]).name == "vicon-plug-in-gait"
    The best set is returned even when incomplete (``.complete`` is False, ``.missing`` names the
    required roles it lacks); :func:`missing_markers_message` words that for an error.
    """
    return rank_marker_sets(names)[0]


def missing_markers_message(best: MarkerSetMatch, names: Sequence[str],
                            overrides: Mapping[str, tuple[str, ...]] | None = None, *, n_names: int = 20) -> str:
    """The error text for a file whose markers fill no set: every missing (or ambiguous) role with
    the names looked for and the closest names in the file, the sets considered, and what to pass."""
    index = MarkerIndex(names)
    mset = next(s for s in MARKER_SETS if s.name == best.name)
    overrides = overrides or {}
    parts = []
    for role in best.missing:
        cands = overrides.get(role, mset.roles.get(role, ()))
        close = index.closest(role, cands)
        parts.append(f"{role} (looked for {' or '.join(cands) or 'nothing'}; "
                     f"closest in the file: {', '.join(close) if close else 'none'})")
    for role, amb in best.ambiguous.items():
        parts.append(f"{role} (ambiguous: {', '.join(amb)} all match; several subjects in one file?)")
    roles = [r for r in best.missing] + list(best.ambiguous)
    shown = sorted(names)[:n_names]
    more = f" and {len(names) - len(shown)} more" if len(names) > len(shown) else ""
    return (f"no marker for role(s) {roles} in any known marker set; closest set {best.name} "
            f"({len(best.roles)} of {len(ROLES)} roles filled) lacks: {'; '.join(parts)}. "
            f"Marker sets considered: {', '.join(MARKER_SET_NAMES)}; "
            f"pass markers={{role: name}} to map this file's {len(names)} markers ({', '.join(shown)}{more})")
