"""Scene events: the world changing while the robot walks (issue 13, re-planning while walking).

A :class:`SceneEvent` is seen when the walk's CoM reaches ``at_m`` and turns the task in force
into another (:meth:`SceneEvent.apply`); ``experiments/walk.py`` then re-plans from the current
state (:func:`motionlm.planning.replan.replan`). Kinds:

- ``window_ends``: a support ends ``early_m`` before the task said (a handrail that stops short):
  the window of ``limb`` that has not ended at ``at_m`` (the first such) gets ``end_m - early_m``;
  a window shortened to nothing (``early_m`` >= its length) is removed.
- ``window_added``: a new support of ``limb`` over ``[start_m, end_m]`` (a table appears);
  ``surface`` says what it is (``handrail`` or ``table``: how the motion and the animation show it).
- ``walk_extended``: the walk becomes ``extra_m`` longer (the goal moved).

Good: SceneEvent(at_m=1.2, kind="window_ends", limb="RH", early_m=0.5)
Bad:  SceneEvent(at_m=1.2, kind="window_ends", limb="RH")          # TaskError: early_m must be > 0
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from motionlm.errors import TaskError
from motionlm.planning.task import HANDS, LIMB_BIT, LIMB_ORDER, ContactWindow, Task

EVENT_KINDS: tuple[str, ...] = ("window_ends", "window_added", "walk_extended")
SURFACES: tuple[str, ...] = ("handrail", "table")


def _number(v: object, name: str, *, low: float = 0.0, strict: bool = False) -> float:
    if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v) or v < low or (strict and v <= low):
        raise TaskError(f"SceneEvent.{name} must be a finite number {'>' if strict else '>='} {low:g}, got {v!r}")
    return float(v)


#: kind -> the settings of a SceneEvent that kind reads (besides at_m, kind and label); the others
#: must keep their defaults, so that none is silently ignored
_READ = {"window_ends": ("limb", "early_m"), "window_added": ("limb", "start_m", "end_m", "surface"),
         "walk_extended": ("extra_m",)}
_UNREAD = {kind: tuple(k for k in ("limb", "early_m", "start_m", "end_m", "extra_m", "surface") if k not in read)
           for kind, read in _READ.items()}


@dataclass(frozen=True, kw_only=True)
class SceneEvent:
    """A change of the scene seen at ``at_m`` along the walk (see the module docstring)."""

    at_m: float
    kind: str
    limb: str | None = None
    early_m: float = 0.0
    start_m: float | None = None
    end_m: float | None = None
    extra_m: float = 0.0
    surface: str = "handrail"
    label: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "at_m", _number(self.at_m, "at_m"))
        if self.kind not in EVENT_KINDS:
            raise TaskError(f"SceneEvent.kind must be one of {EVENT_KINDS}, got {self.kind!r}")
        if self.kind in ("window_ends", "window_added") and self.limb not in LIMB_BIT:
            raise TaskError(f"SceneEvent({self.kind}).limb must be one of {LIMB_ORDER}, got {self.limb!r}")
        if self.kind == "window_ends":
            object.__setattr__(self, "early_m", _number(self.early_m, "early_m", strict=True))
        if self.kind == "window_added":
            if self.start_m is None or self.end_m is None:
                raise TaskError("SceneEvent(window_added) needs start_m and end_m (the new support's extent along the walk)")
            ContactWindow(str(self.limb), self.start_m, self.end_m)  # the window's own checks
            if self.surface not in SURFACES:
                raise TaskError(f"SceneEvent.surface must be one of {SURFACES}, got {self.surface!r}")
            if self.limb not in HANDS and self.surface != "handrail":
                raise TaskError(f"SceneEvent: a {self.surface} is a hand support; limb {self.limb} is a foot")
        if self.kind == "walk_extended":
            object.__setattr__(self, "extra_m", _number(self.extra_m, "extra_m", strict=True))
        defaults = {f.name: f.default for f in dataclasses.fields(self)}
        ignored = [k for k in _UNREAD[self.kind] if getattr(self, k) != defaults[k]]
        if ignored:
            raise TaskError(f"SceneEvent({self.kind}) at {self.at_m:g} m: {', '.join(ignored)} "
                            f"{'is' if len(ignored) == 1 else 'are'} not read by a {self.kind} event, got "
                            f"{', '.join(f'{k}={getattr(self, k)!r}' for k in ignored)} (its settings: "
                            f"{', '.join(_READ[self.kind])}; give a new events list to change an event's kind)")

    def describe(self) -> str:
        """The event in words (the animation's and the report's text): ``label`` where given."""
        if self.label:
            return self.label
        if self.kind == "window_ends":
            return f"{self.limb} support ends {self.early_m:g} m early"
        if self.kind == "window_added":
            return f"a {self.surface} appears for {self.limb} at {self.start_m:g}-{self.end_m:g} m"
        return f"the walk is {self.extra_m:g} m longer"

    def apply(self, task: Task) -> Task:
        """The task after this event. Raises TaskError where it does not apply (no window of the
        limb still ahead at ``at_m``; a new window outside the walk)."""
        if self.kind == "walk_extended":
            return dataclasses.replace(task, distance_m=task.distance_m + self.extra_m)
        if self.kind == "window_added":
            return dataclasses.replace(task, windows=task.windows + (ContactWindow(str(self.limb), self.start_m, self.end_m),))
        ahead = [w for w in task.windows if w.limb == self.limb and w.end_m >= self.at_m]
        if not ahead:
            raise TaskError(f"SceneEvent at {self.at_m:g} m: task {task.name or '(unnamed)'} has no {self.limb} window "
                            f"that has not ended there (its {self.limb} windows: "
                            f"{[(w.start_m, w.end_m) for w in task.windows if w.limb == self.limb]})")
        w = min(ahead, key=lambda w: (w.start_m, w.end_m))
        if not math.isfinite(w.end_m):
            raise TaskError(f"SceneEvent at {self.at_m:g} m: the {self.limb} window [{w.start_m:g}, inf) has no end to "
                            "bring forward; give the limb a finite window in the task")
        rest = [v for v in task.windows if v is not w]
        end = w.end_m - self.early_m
        if end >= w.start_m:
            rest.append(ContactWindow(w.limb, w.start_m, end))
        return dataclasses.replace(task, windows=tuple(rest))


__all__ = ["EVENT_KINDS", "SURFACES", "SceneEvent"]
