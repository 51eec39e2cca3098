"""The planning task (paper Section IV): a straight walk with per-limb support windows.

A :class:`Task` is immutable and validated on construction. Distances are measured along the walk
from the start CoM position, in metres.

- ``distance_m``: the walk; constraint 1 asks the plan's translations to sum to at least this.
- ``windows``: where a limb may provide support (constraint 2). A limb without a window is
  governed by the defaults: feet on the floor everywhere (``[0, inf)``), hands nowhere. Giving a
  window for a foot replaces its default.
- ``max_hold_m``: the longest distance a limb may stay in one continuous contact (constraint 3).
- ``start_token`` / ``end_token``: w_1 and w_n (constraint 4); the default is the neutral
  double-foot shape pose ``LFRF_1`` (the paper's blue pose of Fig. 4).
- ``penalty_per_unused_contact``: added for every limb that could support a pose (a window covers
  the pose's position) but does not; 2 per limb gives Table III's Pen. column.
- ``robot_height_m``: when set, the translation model scales its translations by
  ``robot_height_m / subject_height_m`` (paper Section V).
- ``max_slip_m`` (not in the paper; None: the paper's constraints only): for every run of
  consecutive poses keeping a limb in contact, the world x of that contact implied by the plan
  (each pose's CoM position plus the limb's offset in its representative,
  :mod:`motionlm.planning.slip`) stays within an interval this wide: a held hand or foot that
  the poses would have slide further cannot be executed with the limb fixed. Planning with it
  needs the catalogue's representatives (``Problem(..., representatives=...)``).

Good: Task(distance_m=6.0, windows=(ContactWindow("RH", 1.0, 3.0),))
Bad:  Task(distance_m=6.0, windows=(ContactWindow("RH", 5.0, 7.0),))   # TaskError: outside the walk
"""

from __future__ import annotations

import dataclasses
import functools
import math
import types
from dataclasses import dataclass, field
from typing import Iterable, Mapping

from motionlm.errors import ConfigError, TaskError, UnknownTokenError
from motionlm.motion.record import LIMBS
from motionlm.segmentation.taxonomy import support_limbs, token_support

#: the limbs in the project's order (LF, RF, LH, RH: the 12-D pose vector's); bit i of a mask is LIMB_ORDER[i]
LIMB_ORDER: tuple[str, ...] = LIMBS
LIMB_BIT: dict[str, int] = {limb: 1 << i for i, limb in enumerate(LIMB_ORDER)}
FEET: tuple[str, ...] = ("LF", "RF")
HANDS: tuple[str, ...] = ("LH", "RH")
DEFAULT_MAX_HOLD_M: dict[str, float] = {"LF": 2.0, "RF": 2.0, "LH": 1.5, "RH": 1.5}
NEUTRAL_TOKEN = "LFRF_1"
#: start_token / end_token value resolved by :meth:`Task.resolve_neutral` from the catalogue
NEUTRAL = "neutral"
#: positions closer than this are equal (translations are sums of float means)
POSITION_TOL_M = 1e-9


def limbs_mask(limbs: Iterable[str]) -> int:
    """Bit mask of limbs: LF=1, RF=2, LH=4, RH=8."""
    m = 0
    for limb in limbs:
        m |= LIMB_BIT[limb]
    return m


@functools.lru_cache(maxsize=65536)
def token_mask(token: str) -> int:
    """The bit mask of the limbs in contact in shape pose ``token`` ('LFRH_2' -> LF|RH); cached
    (a function of the name alone: every Problem asks it for the whole vocabulary)."""
    return limbs_mask(support_limbs(token_support(token)))


def mask_limbs(mask: int) -> tuple[str, ...]:
    return tuple(limb for limb in LIMB_ORDER if mask & LIMB_BIT[limb])


@dataclass(frozen=True, slots=True)
class ContactWindow:
    """Limb ``limb`` may provide support at positions ``start_m <= x <= end_m`` (closed)."""

    limb: str
    start_m: float
    end_m: float

    def __post_init__(self) -> None:
        if self.limb not in LIMB_BIT:
            raise TaskError(f"ContactWindow.limb must be one of {LIMB_ORDER}, got {self.limb!r}")
        for name in ("start_m", "end_m"):
            v = getattr(self, name)
            if not isinstance(v, (int, float)) or math.isnan(v):
                raise TaskError(f"ContactWindow({self.limb}).{name} must be a number, got {v!r}")
            object.__setattr__(self, name, float(v))
        if self.start_m < 0:
            raise TaskError(f"ContactWindow({self.limb}): start_m={self.start_m} is before the start of the walk (0 m)")
        if self.end_m < self.start_m:
            raise TaskError(f"ContactWindow({self.limb}): end_m={self.end_m} < start_m={self.start_m}; "
                            "give the window as [start_m, end_m] with start_m <= end_m")

    def covers(self, position_m: float) -> bool:
        return self.start_m - POSITION_TOL_M <= position_m <= self.end_m + POSITION_TOL_M


@dataclass(frozen=True, kw_only=True)
class Task:
    """A straight-line locomotion task (see the module docstring)."""

    distance_m: float
    windows: tuple[ContactWindow, ...] = ()
    max_hold_m: Mapping[str, float] = field(default_factory=lambda: dict(DEFAULT_MAX_HOLD_M))
    start_token: str = NEUTRAL_TOKEN
    end_token: str = NEUTRAL_TOKEN
    penalty_per_unused_contact: float = 2.0
    robot_height_m: float | None = None
    name: str = ""
    max_slip_m: float | None = None

    def __post_init__(self) -> None:
        d = self.distance_m
        if not isinstance(d, (int, float)) or not math.isfinite(d) or d <= 0:
            raise TaskError(f"Task {self.name or '(unnamed)'}: distance_m must be a finite number > 0, got {d!r}")
        object.__setattr__(self, "distance_m", float(d))
        wins = tuple(w if isinstance(w, ContactWindow) else ContactWindow(**dict(w)) for w in self.windows)
        for w in wins:
            if w.limb in HANDS or math.isfinite(w.end_m):
                if w.end_m > self.distance_m + POSITION_TOL_M:
                    raise TaskError(
                        f"Task {self.name or '(unnamed)'}: window {w.limb} [{w.start_m}, {w.end_m}] m ends outside "
                        f"the walk of {self.distance_m} m; windows must lie within [0, distance_m]")
        object.__setattr__(self, "windows", tuple(sorted(wins, key=lambda w: (LIMB_ORDER.index(w.limb), w.start_m, w.end_m))))
        holds = dict(DEFAULT_MAX_HOLD_M)
        unknown = set(self.max_hold_m) - set(LIMB_BIT)
        if unknown:
            raise TaskError(f"Task {self.name or '(unnamed)'}: max_hold_m names unknown limbs {sorted(unknown)}; "
                            f"limbs are {LIMB_ORDER}")
        for limb, v in self.max_hold_m.items():
            if not isinstance(v, (int, float)) or math.isnan(v) or v < 0:
                raise TaskError(f"Task {self.name or '(unnamed)'}: max_hold_m[{limb}] must be a number >= 0, got {v!r}")
            holds[limb] = float(v)
        object.__setattr__(self, "max_hold_m", types.MappingProxyType(holds))  # read-only
        for name in ("start_token", "end_token"):
            tok = getattr(self, name)
            if tok == NEUTRAL:
                continue
            try:
                token_support(tok)
            except UnknownTokenError as exc:
                raise TaskError(f"Task {self.name or '(unnamed)'}: {name}: {exc}") from None
        p = self.penalty_per_unused_contact
        if not isinstance(p, (int, float)) or not math.isfinite(p) or p < 0:
            raise TaskError(f"Task {self.name or '(unnamed)'}: penalty_per_unused_contact must be a finite number >= 0, got {p!r}")
        object.__setattr__(self, "penalty_per_unused_contact", float(p))
        if self.robot_height_m is not None:
            h = self.robot_height_m
            if not isinstance(h, (int, float)) or not math.isfinite(h) or h <= 0:
                raise TaskError(f"Task {self.name or '(unnamed)'}: robot_height_m must be > 0 or null, got {h!r}")
            object.__setattr__(self, "robot_height_m", float(h))
        if self.max_slip_m is not None:
            v = self.max_slip_m
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
                raise TaskError(f"Task {self.name or '(unnamed)'}: max_slip_m must be a finite number >= 0 (m) or "
                                f"null (no slip constraint), got {v!r}")
            object.__setattr__(self, "max_slip_m", float(v))
        # constraint 4 against constraint 2: start at 0 m, end at distance_m must be allowed
        start_mask, end_mask = _token_or_neutral_mask(self.start_token), _token_or_neutral_mask(self.end_token)
        if start_mask & ~self.allowed_mask(0.0):
            raise TaskError(f"Task {self.name or '(unnamed)'}: start_token {self.start_token} uses "
                            f"{mask_limbs(start_mask & ~self.allowed_mask(0.0))}, not available at 0 m")
        if end_mask & ~self.allowed_mask(self.distance_m):
            raise TaskError(f"Task {self.name or '(unnamed)'}: end_token {self.end_token} uses "
                            f"{mask_limbs(end_mask & ~self.allowed_mask(self.distance_m))}, not available at "
                            f"{self.distance_m} m")

    def __hash__(self) -> int:
        return hash((self.distance_m, self.windows, tuple(sorted(self.max_hold_m.items())), self.start_token,
                     self.end_token, self.penalty_per_unused_contact, self.robot_height_m, self.name, self.max_slip_m))

    # ---- constraint 2 ---------------------------------------------------------------------
    def limb_windows(self, limb: str) -> tuple[ContactWindow, ...]:
        """The windows of ``limb``, defaults applied (feet everywhere, hands nowhere)."""
        own = tuple(w for w in self.windows if w.limb == limb)
        if own or limb in HANDS:
            return own
        return (ContactWindow(limb, 0.0, math.inf),)

    def allowed_mask(self, position_m: float) -> int:
        """Bit mask of the limbs that may support a pose at ``position_m``."""
        m = 0
        for limb in LIMB_ORDER:
            if any(w.covers(position_m) for w in self.limb_windows(limb)):
                m |= LIMB_BIT[limb]
        return m

    def allowed_limbs(self, position_m: float) -> tuple[str, ...]:
        return mask_limbs(self.allowed_mask(position_m))

    def breakpoints_m(self) -> tuple[float, ...]:
        """Every finite window bound, sorted: ``allowed_mask`` is constant between them."""
        pts = {0.0}
        for limb in LIMB_ORDER:
            for w in self.limb_windows(limb):
                pts.add(w.start_m)
                if math.isfinite(w.end_m):
                    pts.add(w.end_m)
        return tuple(sorted(pts))

    def penalty(self, token: str, position_m: float) -> float:
        """The penalty of pose ``token`` at ``position_m``: per available limb it does not use."""
        unused = self.allowed_mask(position_m) & ~token_mask(token)
        return self.penalty_per_unused_contact * bin(unused).count("1")

    def usable_limbs(self) -> int:
        """Bit mask of the limbs available somewhere on the walk."""
        m = 0
        for limb in LIMB_ORDER:
            if self.limb_windows(limb):
                m |= LIMB_BIT[limb]
        return m

    def resolve_neutral(self, representatives: Mapping[str, object]) -> "Task":
        """Replace start/end ``"neutral"`` by the double-foot shape pose with the feet side by side
        (the LFRF representative with the smallest |x_LF - x_RF| in the body frame)."""
        if NEUTRAL not in (self.start_token, self.end_token):
            return self
        tok = neutral_token(representatives)
        return dataclasses.replace(
            self, start_token=tok if self.start_token == NEUTRAL else self.start_token,
            end_token=tok if self.end_token == NEUTRAL else self.end_token)

    # ---- config I/O -----------------------------------------------------------------------
    def __reduce__(self):
        """Pickle by value (``max_hold_m`` is a read-only mapping proxy, which pickle refuses), so
        a task travels to worker processes."""
        kw = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        kw["max_hold_m"] = dict(kw["max_hold_m"])
        return (_rebuild_task, (kw,))

    @classmethod
    def from_config(cls, cfg: Mapping) -> "Task":
        """Build from a mapping (conf/task/*.yaml, whose schema this class is): windows as a list
        of {limb, start_m, end_m}. A wrong type or an unknown key raises TaskError naming it."""
        from motionlm._config import build

        if isinstance(cfg, Task):
            return cfg
        try:
            return build(cls, cfg, where="task")
        except TaskError:
            raise
        except ConfigError as exc:
            raise TaskError(str(exc)) from None

    def to_dict(self) -> dict:
        """The task as conf/task/*.yaml holds it; ``max_slip_m`` only when set (a task without it
        writes what it wrote before the option existed)."""
        out = {
            "name": self.name, "distance_m": self.distance_m,
            "windows": [{"limb": w.limb, "start_m": w.start_m, "end_m": w.end_m} for w in self.windows],
            "max_hold_m": dict(self.max_hold_m), "start_token": self.start_token, "end_token": self.end_token,
            "penalty_per_unused_contact": self.penalty_per_unused_contact, "robot_height_m": self.robot_height_m,
        }
        if self.max_slip_m is not None:
            out["max_slip_m"] = self.max_slip_m
        return out


def _token_or_neutral_mask(token: str) -> int:
    return limbs_mask(FEET) if token == NEUTRAL else token_mask(token)


def neutral_token(representatives: Mapping[str, object]) -> str:
    """The LFRF shape pose of standing upright with the feet side by side under the body: the least
    fore-aft gap between the feet plus the least fore-aft offset of their midpoint from the pelvis
    (a pose with both feet together but well ahead of a pelvis pushed back by a forward lean is
    not the neutral stance); ties: the token name."""
    best = None
    for tok in sorted(representatives):
        try:
            if token_support(tok) != "LFRF":
                continue
        except UnknownTokenError:
            continue
        v = [float(x) for x in list(representatives[tok])]
        if len(v) != 12:
            raise TaskError(f"neutral_token: representative of {tok} has {len(v)} values, expected 12 (LF, RF, LH, RH xyz)")
        gap = abs(v[0] - v[3]) + abs(0.5 * (v[0] + v[3]))
        if best is None or gap < best[0]:
            best = (gap, tok)
    if best is None:
        raise TaskError("start_token/end_token 'neutral': the catalogue has no LFRF shape pose to stand in")
    return best[1]


def _rebuild_task(kw: dict) -> "Task":
    return Task(**kw)


def paper_task(number: int, representatives: Mapping[str, object] | None = None) -> Task:
    """The paper's three tasks (Section V). Start and end are ``LFRF_1``, or, given the
    catalogue's representatives, the neutral double-foot pose (:func:`neutral_token`)."""
    from motionlm.paper import PAPER_TASKS

    if number not in PAPER_TASKS:
        raise TaskError(f"paper_task: the paper has tasks {', '.join(map(str, sorted(PAPER_TASKS)))}, got {number!r}")
    task = Task.from_config(PAPER_TASKS[number])
    if representatives is not None:
        return task.resolve_neutral(representatives)
    return dataclasses.replace(task, start_token=NEUTRAL_TOKEN, end_token=NEUTRAL_TOKEN)


def long_walk_task(distance_m: float, *, window_m: float = 2.0, period_m: float = 4.0, first_m: float = 1.0,
                   limb: str = "RH") -> Task:
    """A straight walk of ``distance_m`` with a ``limb`` window of ``window_m`` every ``period_m``:
    ``[first_m + i period_m, first_m + i period_m + window_m]`` for every i whose window ends within
    the walk (6 m: paper task 1's right hand 1-3 m; 12 m: 1-3, 5-7, 9-11 m). Start and end are
    'neutral' (resolve them with :meth:`Task.resolve_neutral`). Raises TaskError for a window
    longer than its period (the windows would overlap) or a non-positive length."""
    for name, v in (("window_m", window_m), ("period_m", period_m)):
        if not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
            raise TaskError(f"long_walk_task: {name} must be a finite number > 0, got {v!r}")
    if window_m >= period_m:
        raise TaskError(f"long_walk_task: window_m={window_m} must be shorter than period_m={period_m} "
                        "(consecutive windows would overlap)")
    wins = []
    i = 0
    while first_m + i * period_m + window_m <= distance_m + POSITION_TOL_M:
        a = first_m + i * period_m
        wins.append(ContactWindow(limb, a, a + window_m))
        i += 1
    return Task(name=f"long_walk_{distance_m:g}m", distance_m=distance_m, windows=tuple(wins),
                start_token=NEUTRAL, end_token=NEUTRAL)
