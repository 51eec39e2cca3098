"""The planner's options: one frozen dataclass per search strategy, the schema of
``conf/planner/<strategy>.yaml`` (Hydra structured configs) and the defaults of the search
functions in :mod:`motionlm.planning.search` (which take them from here).

- :class:`AStarOptions`: exact A* with an admissible heuristic.
- :class:`BeamOptions`: width-k beam, one batched ``logprobs`` call per step.
- :class:`BestFirstOptions`: the paper's Algorithm 1.

:func:`planner_options` turns a mapping into ``(strategy, keyword options)``. A wrong type, an
unknown key or an out-of-range value raises ConfigError naming the key.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Mapping

from motionlm._config import build
from motionlm.errors import ConfigError

HEURISTICS = ("auto", "lm", "penalty", "none")
#: the most poses of context the model bound of the heuristic conditions on
MAX_CONTEXT = 4
#: the distance cell of the heuristic's dynamic programme (metres)
DEFAULT_CELL_M = 0.01


def _check_budget(o: Any) -> None:
    if o.max_iterations < 1:
        raise ConfigError(f"planner.max_iterations must be >= 1, got {o.max_iterations}")
    if not o.time_limit_s > 0:
        raise ConfigError(f"planner.time_limit_s must be > 0, got {o.time_limit_s}")


def _check_heuristic(o: Any) -> None:
    if o.heuristic not in HEURISTICS:
        raise ConfigError(f"planner.heuristic must be one of {', '.join(HEURISTICS)}, got {o.heuristic!r}")
    if o.max_heuristic_states < 1:
        raise ConfigError(f"planner.max_heuristic_states must be >= 1, got {o.max_heuristic_states}")
    if not o.cell_m > 0:
        raise ConfigError(f"planner.cell_m must be > 0, got {o.cell_m}")
    if not 1 <= o.context <= MAX_CONTEXT:
        raise ConfigError(f"planner.context must be in 1..{MAX_CONTEXT}, got {o.context}")


@dataclass(frozen=True, kw_only=True)
class _InformedOptions:
    """The heuristic and the budget that A* and the beam share. heuristic: auto | lm | penalty |
    none; cell_m: the distance cell of the heuristic's dynamic programme; context: poses of
    context the model bound conditions on (1..4: more is tighter and slower to build)."""

    heuristic: str = "auto"
    max_heuristic_states: int = 50_000
    cell_m: float = DEFAULT_CELL_M
    context: int = 3
    time_limit_s: float = 60.0

    def _check(self, strategy: str) -> None:
        if self.strategy != strategy:  # type: ignore[attr-defined]
            raise ConfigError(f"planner.strategy: {type(self).__name__} has strategy {strategy!r}, "
                              f"got {self.strategy!r}")  # type: ignore[attr-defined]
        _check_heuristic(self)
        _check_budget(self)


@dataclass(frozen=True, kw_only=True)
class AStarOptions(_InformedOptions):
    """Exact A*: admissible DP heuristic (the model bound when the model's states can be
    enumerated), no pruning."""

    strategy: str = "astar"
    max_iterations: int = 200_000

    def __post_init__(self) -> None:
        self._check("astar")


@dataclass(frozen=True, kw_only=True)
class BeamOptions(_InformedOptions):
    """Width-``width`` beam over the frontier (for neural models); heuristic options as A*'s."""

    strategy: str = "beam"
    width: int = 16
    max_iterations: int = 1_000

    def __post_init__(self) -> None:
        if self.width < 1:
            raise ConfigError(f"planner.width must be >= 1, got {self.width}")
        self._check("beam")


@dataclass(frozen=True, kw_only=True)
class BestFirstOptions:
    """Algorithm 1 of the paper: best-first over paths, every ``prune_period`` iterations the
    paths more than ``prune_thresh_m`` behind the best are dropped (0: no pruning, exhaustive).
    The paper gives no values; 10 and 0.25 m plan all three paper tasks in seconds
    (docs/planning.md). merge_states (not in the paper): keep only the cheapest path per state."""

    strategy: str = "best_first"
    prune_period: int = 10
    prune_thresh_m: float = 0.25
    max_iterations: int = 200_000
    time_limit_s: float = 60.0
    merge_states: bool = False

    def __post_init__(self) -> None:
        if self.strategy != "best_first":
            raise ConfigError(f"planner.strategy: best-first options have strategy 'best_first', got {self.strategy!r}")
        if self.prune_period < 0:
            raise ConfigError(f"planner.prune_period must be >= 0 (0 = no pruning), got {self.prune_period}")
        if not self.prune_thresh_m >= 0:
            raise ConfigError(f"planner.prune_thresh_m must be >= 0, got {self.prune_thresh_m}")
        _check_budget(self)


#: strategy -> the dataclass of its options
PLANNER_OPTIONS: dict[str, type] = {"astar": AStarOptions, "beam": BeamOptions, "best_first": BestFirstOptions}


def planner_options(cfg: Mapping | Any) -> tuple[str, dict]:
    """(strategy, keyword options of its search function) from a conf/planner/*.yaml mapping or
    an options dataclass; a wrong type, an unknown key or an out-of-range value is refused."""
    if not dataclasses.is_dataclass(cfg):
        if not isinstance(cfg, Mapping):
            raise ConfigError(f"planner: expected the planner's options (a mapping with 'strategy'), got {cfg!r}")
        strategy = cfg.get("strategy")
        if strategy not in PLANNER_OPTIONS:
            raise ConfigError(f"planner.strategy must be one of {sorted(PLANNER_OPTIONS)}, got {strategy!r}")
        cfg = build(PLANNER_OPTIONS[str(strategy)], cfg, where="planner")
    options = {f.name: getattr(cfg, f.name) for f in dataclasses.fields(cfg)}
    return str(options.pop("strategy")), options


__all__ = ["AStarOptions", "BeamOptions", "BestFirstOptions", "PLANNER_OPTIONS", "planner_options", "HEURISTICS",
           "DEFAULT_CELL_M", "MAX_CONTEXT"]
