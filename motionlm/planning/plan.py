"""The Plan record: the token sequence with the paper's Table III columns and search statistics.

Every step i (1-based) is the transition w_i -> w_{i+1}: its CoM translation, the distance reached,
log10 P(w_{i+1} | <s> w_1 .. w_i) under the model, and the penalty of the destination pose.
The plan's score is ``log10_prob - penalty`` (paper expression (1)); ``log10_prob`` includes
log10 P(w_1 | <s>), which is the same for every plan of a task (the start pose is fixed).
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Mapping

from motionlm._io import atomic_write_json
from motionlm.errors import InvalidRecordError

if TYPE_CHECKING:  # pragma: no cover  (pandas is imported where a table is built: not by the plan app)
    import pandas as pd

PLAN_FORMAT_VERSION = 1
#: certified gaps below this are float rounding (the bound and the score sum costs in other orders)
_GAP_TOL = 1e-9
TABLE3_COLUMNS = ("Origin Pose", "Destination P.", "Transl.", "Dist.", "LM Prob.", "Pen.")


@dataclass(frozen=True, slots=True)
class PlanStep:
    """One transition of a plan (a row of Table III)."""

    index: int
    origin: str
    destination: str
    translation_m: float
    distance_m: float
    log10_prob: float
    penalty: float
    estimated: bool = False  # the translation comes from the geometric estimate

    @property
    def prob(self) -> float:
        return 10.0 ** self.log10_prob


@dataclass(frozen=True, slots=True)
class SearchStats:
    """What the search did: iterations as the paper counts them (paths taken from the frontier),
    expansions (paths scored and inserted), model calls, wall time."""

    strategy: str
    iterations: int
    expansions: int
    lm_calls: int
    time_s: float
    heuristic: str = "none"
    pruned: int = 0
    heuristic_time_s: float = 0.0  # building the heuristic (0 when it came from the cache)
    #: a certified lower bound on the optimal cost (-score) of the task, None when the strategy gives
    #: none: A*'s own cost (exact); beam's max(h(start), min(its cost, f of every path it dropped))
    cost_lower_bound: float | None = None


@dataclass(frozen=True, kw_only=True)
class Plan:
    """A planned pose sequence (``tokens`` = w_1 .. w_n) with per-step details."""

    tokens: tuple[str, ...]
    steps: tuple[PlanStep, ...]
    start_log10_prob: float
    start_penalty: float
    stats: SearchStats
    task_name: str = ""
    translation_scale: float = 1.0
    complete: bool = True
    #: where w_1 stands along the walk (m): 0 for a plan from the start, the current position for a
    #: re-plan (motionlm.planning.replan), whose steps' distance_m continue from it
    start_m: float = 0.0

    def __post_init__(self) -> None:
        if len(self.steps) != len(self.tokens) - 1:
            raise InvalidRecordError(f"Plan: {len(self.tokens)} tokens need {len(self.tokens) - 1} steps, "
                                     f"got {len(self.steps)}")

    @property
    def log10_prob(self) -> float:
        return self.start_log10_prob + math.fsum(s.log10_prob for s in self.steps)

    @property
    def penalty(self) -> float:
        return self.start_penalty + math.fsum(s.penalty for s in self.steps)

    @property
    def score(self) -> float:
        """log10 P(W) - penalty(W): the objective of expression (1)."""
        return self.log10_prob - self.penalty

    @property
    def certified_gap(self) -> float | None:
        """How far this plan's score can be below the optimum: -score - ``stats.cost_lower_bound``
        (>= 0; 0 proves the plan optimal; below 1e-9, the rounding of summing the costs in another
        order, it is 0). None when the search certifies no bound (best_first)."""
        lb = self.stats.cost_lower_bound
        if lb is None:
            return None
        gap = -self.score - lb
        return gap if gap > _GAP_TOL else 0.0

    @property
    def distance_m(self) -> float:
        return self.steps[-1].distance_m if self.steps else self.start_m

    def positions_m(self) -> tuple[float, ...]:
        """The position of every pose w_1 .. w_n along the walk."""
        return (self.start_m,) + tuple(s.distance_m for s in self.steps)

    # ---- Table III ------------------------------------------------------------------------
    def to_dataframe(self) -> pd.DataFrame:
        """Table III: one row per transition, probabilities in [0, 1], penalties as negatives."""
        import pandas as pd

        rows = [{"Origin Pose": s.origin, "Destination P.": s.destination, "Transl.": s.translation_m,
                 "Dist.": s.distance_m, "LM Prob.": s.prob, "Pen.": -s.penalty} for s in self.steps]
        df = pd.DataFrame(rows, columns=list(TABLE3_COLUMNS))
        df.index = pd.RangeIndex(1, len(rows) + 1)
        return df

    def to_markdown(self) -> str:
        head = "| | " + " | ".join(TABLE3_COLUMNS) + " |\n|---:|---|---|---:|---:|---:|---:|\n"
        body = "".join(
            f"| {s.index} | {s.origin} | {s.destination} | {s.translation_m:.2f}m{'*' if s.estimated else ''} | "
            f"{s.distance_m:.2f}m | {s.prob:.2f} | {_pen(s.penalty)} |\n" for s in self.steps)
        st = self.stats
        foot = (f"\nscore {self.score:.3f} = log10 P(W) {self.log10_prob:.3f} - penalty {self.penalty:g}; "
                f"{len(self.tokens)} poses, {self.distance_m:.2f} m; {st.strategy}: {st.iterations} iterations, "
                f"{st.expansions} expansions, {st.lm_calls} model calls, {st.time_s * 1e3:.1f} ms"
                f"{f' (+ {st.heuristic_time_s * 1e3:.0f} ms building the heuristic)' if st.heuristic_time_s else ''}\n")
        if any(s.estimated for s in self.steps):
            foot += "\n\\* translation from the geometric estimate (transition unseen in the corpus)\n"
        return head + body + foot

    # ---- JSON -----------------------------------------------------------------------------
    def to_dict(self) -> dict:
        out = {
            "format": "motionlm.Plan", "version": PLAN_FORMAT_VERSION, "task": self.task_name,
            "tokens": list(self.tokens), "steps": [asdict(s) for s in self.steps],
            "start_log10_prob": self.start_log10_prob, "start_penalty": self.start_penalty,
            "log10_prob": self.log10_prob, "penalty": self.penalty, "score": self.score,
            "distance_m": self.distance_m, "translation_scale": self.translation_scale,
            "complete": self.complete, "stats": asdict(self.stats),
        }
        if self.start_m:
            out["start_m"] = self.start_m  # a re-plan's; absent (0) for a plan from the start
        return out

    def save_json(self, path: str | Path) -> Path:
        return atomic_write_json(path, self.to_dict())

    @classmethod
    def from_dict(cls, obj: Mapping, *, where: str = "<dict>") -> "Plan":
        if obj.get("format") != "motionlm.Plan" or obj.get("version") != PLAN_FORMAT_VERSION:
            raise InvalidRecordError(f"{where}: not a motionlm.Plan version {PLAN_FORMAT_VERSION} record "
                                     f"(format={obj.get('format')!r}, version={obj.get('version')!r})")
        try:
            return cls(tokens=tuple(obj["tokens"]), steps=tuple(PlanStep(**s) for s in obj["steps"]),
                       start_log10_prob=float(obj["start_log10_prob"]), start_penalty=float(obj["start_penalty"]),
                       stats=SearchStats(**obj["stats"]), task_name=str(obj.get("task", "")),
                       translation_scale=float(obj.get("translation_scale", 1.0)),
                       complete=bool(obj.get("complete", True)), start_m=float(obj.get("start_m", 0.0)))
        except (KeyError, TypeError, ValueError) as exc:
            raise InvalidRecordError(f"{where}: malformed Plan record: {exc}") from exc

    @classmethod
    def read_json(cls, path: str | Path) -> "Plan":
        try:
            obj = json.loads(Path(path).read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError) as exc:
            raise InvalidRecordError(f"{path}: cannot read Plan JSON: {exc}") from exc
        return cls.from_dict(obj, where=str(path))


def _pen(penalty: float) -> str:
    return "0" if penalty == 0 else f"{-penalty:g}"
