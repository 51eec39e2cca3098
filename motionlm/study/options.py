"""Light settings of the study layer (no numpy/pandas import): what the apps' typed schema needs."""

from __future__ import annotations

from dataclasses import dataclass

from motionlm.errors import ConfigError

#: the judges of the planning-quality suite (motionlm.study.planning_quality)
JUDGES = ("heldout_ngram", "mixture")


@dataclass(frozen=True, kw_only=True)
class PlanningQualitySettings:
    """The planning-quality suite: ``n_random`` random tasks (seed ``seed``) beside the paper's,
    the judge, the planners (A* for n-grams, a beam of ``beam_width`` for the others) and the
    per-plan time limit."""

    n_random: int = 12
    seed: int = 0
    judge: str = "heldout_ngram"
    judge_order: int = 3
    beam_width: int = 16
    time_limit_s: float = 20.0
    n_folds: int = 5
    workers: int = 2  # processes planning the models side by side (1: in this process)

    def __post_init__(self) -> None:
        if self.n_random < 0:
            raise ConfigError(f"planning.n_random must be >= 0, got {self.n_random}")
        if self.seed < 0:
            raise ConfigError(f"planning.seed must be >= 0 (the random tasks' generator), got {self.seed}")
        if self.judge not in JUDGES:
            raise ConfigError(f"planning.judge must be one of {JUDGES}, got {self.judge!r}")
        if not 1 <= self.judge_order <= 9:
            raise ConfigError(f"planning.judge_order must be in 1..9, got {self.judge_order}")
        if self.beam_width < 1:
            raise ConfigError(f"planning.beam_width must be >= 1, got {self.beam_width}")
        if not self.time_limit_s > 0:
            raise ConfigError(f"planning.time_limit_s must be > 0, got {self.time_limit_s}")
        if self.workers < 1:
            raise ConfigError(f"planning.workers must be >= 1, got {self.workers}")
        if self.n_folds < 2:
            raise ConfigError(f"planning.n_folds must be >= 2, got {self.n_folds}")


__all__ = ["PlanningQualitySettings", "JUDGES"]
