"""The translation model: the CoM translation of each shape-pose transition (paper Section III-B).

``TranslationModel().fit(corpus)`` learns, for every observed transition (origin, destination),
the mean of its CoM translations (``PoseCorpus.transitions()``). The planner expands a pose only
by the transitions this model knows, so by default **unseen transitions are not expanded**: the
corpus gives no evidence that the robot can make them, nor how far they move the CoM.

Optionally (``geometric_estimate=True`` and ``representatives`` given to ``fit``), a transition
the corpus never shows is estimated from the shape-pose representatives' geometry (12-D: LF,
RF, LH, RH relative to the pelvis in the body frame, x forward): a limb in contact in both poses
stays put, so the pelvis moves forward by ``x_limb(origin) - x_limb(destination)``; the estimate
is the mean of this over the shared support limbs, kept when positive. Transitions without a
shared support limb get no estimate (a flight phase is not modelled).

``scale(task)`` gives ``robot_height_m / subject_height_m`` when the task names a robot.
"""

from __future__ import annotations

from dataclasses import dataclass

import math
from typing import Mapping

import numpy as np

from motionlm.corpus import PoseCorpus
from motionlm.errors import ConfigError, NotFittedError
from motionlm.motion.record import LIMBS
from motionlm.segmentation.taxonomy import support_limbs, token_support


@dataclass(frozen=True, kw_only=True)
class TranslationSettings:
    """How the translation model is fitted (the ``translation`` of conf/plan.yaml and of
    conf/reproduce.yaml's ``plans``): transitions seen fewer than ``min_count`` times are dropped;
    ``geometric_estimate`` estimates unseen transitions from the representatives' geometry."""

    min_count: int = 1
    geometric_estimate: bool = False

    def __post_init__(self) -> None:
        if self.min_count < 1:
            raise ConfigError(f"translation.min_count must be >= 1, got {self.min_count}")


class TranslationModel:
    """Mean CoM translation per transition, learned from a PoseCorpus (scikit-learn contract).

    min_count: transitions seen fewer times are dropped.
    geometric_estimate: estimate unseen transitions from the representatives (see module doc).
    default_subject_height_m: used when the corpus metadata gives no subject height.
    """

    def __init__(self, *, min_count: int = TranslationSettings.min_count,
                 geometric_estimate: bool = TranslationSettings.geometric_estimate,
                 default_subject_height_m: float = 1.75) -> None:
        self.min_count = min_count
        self.geometric_estimate = geometric_estimate
        self.default_subject_height_m = default_subject_height_m

    def fit(self, corpus: PoseCorpus, representatives: Mapping[str, np.ndarray] | None = None) -> "TranslationModel":
        if not isinstance(self.min_count, int) or self.min_count < 1:
            raise ConfigError(f"TranslationModel.min_count must be an int >= 1, got {self.min_count!r}")
        if self.geometric_estimate and not representatives:
            raise ConfigError("TranslationModel(geometric_estimate=True).fit needs the catalogue's representatives "
                              "(token -> 12-D vector); pass representatives=catalogue.representatives_")
        table: dict[tuple[str, str], float] = {}
        counts: dict[tuple[str, str], int] = {}
        for row in corpus.transition_rows():
            if row["count"] >= self.min_count and math.isfinite(row["mean_m"]):
                table[(row["origin"], row["destination"])] = float(row["mean_m"])
                counts[(row["origin"], row["destination"])] = int(row["count"])
        if not table:
            raise ConfigError("TranslationModel.fit: the corpus has no transition with a known CoM translation "
                              "(a corpus read from SRILM text has none: use the JSON corpus of a prepare run)")
        estimated: dict[tuple[str, str], float] = {}
        if self.geometric_estimate:
            reps = {t: np.asarray(v, dtype=float).reshape(12) for t, v in representatives.items()}
            for a in sorted(reps):
                for b in sorted(reps):
                    if (a, b) in table:
                        continue
                    est = geometric_translation_m(a, reps[a], b, reps[b])
                    if est is not None:
                        estimated[(a, b)] = est
        heights = [float(s.meta["subject_height_m"]) for s in corpus.sentences
                   if isinstance(s.meta.get("subject_height_m"), (int, float)) and s.meta["subject_height_m"] > 0]
        self.subject_height_m_ = float(np.mean(heights)) if heights else float(self.default_subject_height_m)
        self.observed_ = dict(sorted(table.items()))
        self.counts_ = dict(sorted(counts.items()))
        self.estimated_ = dict(sorted(estimated.items()))
        self.translations_ = {**self.estimated_, **self.observed_}
        self.tokens_ = tuple(sorted({t for pair in self.translations_ for t in pair}))
        return self

    def _check(self) -> None:
        if not hasattr(self, "translations_"):
            raise NotFittedError("This TranslationModel instance is not fitted yet. Call 'fit' with a PoseCorpus first.")

    def translation_m(self, origin: str, destination: str) -> float | None:
        """The (unscaled) mean CoM translation of the transition, or None when it is unknown."""
        self._check()
        return self.translations_.get((origin, destination))

    def is_estimated(self, origin: str, destination: str) -> bool:
        self._check()
        return (origin, destination) in self.estimated_

    def successors(self, origin: str) -> list[tuple[str, float]]:
        """(destination, translation_m) of every known transition from ``origin``, sorted."""
        self._check()
        return [(b, t) for (a, b), t in self.translations_.items() if a == origin]

    def scale(self, robot_height_m: float | None) -> float:
        """The factor applied to every translation: robot_height_m / subject_height_m (1 without a robot)."""
        self._check()
        return 1.0 if robot_height_m is None else float(robot_height_m) / self.subject_height_m_

    def to_dict(self) -> dict:
        self._check()
        return {"subject_height_m": self.subject_height_m_,
                "observed": [[a, b, t, self.counts_[(a, b)]] for (a, b), t in self.observed_.items()],
                "estimated": [[a, b, t] for (a, b), t in self.estimated_.items()]}


def fit_translation(corpus: PoseCorpus, settings: TranslationSettings | Mapping | None = None, *,
                    representatives: Mapping[str, np.ndarray] | None = None) -> TranslationModel:
    """The translation model ``settings`` (a mapping is checked: :func:`motionlm._config.build`)
    describes, fitted on ``corpus``; the catalogue's ``representatives`` are used when
    ``geometric_estimate`` is on."""
    from motionlm._config import build

    s = build(TranslationSettings, settings, where="translation")
    return TranslationModel(min_count=s.min_count, geometric_estimate=s.geometric_estimate).fit(
        corpus, representatives=representatives if s.geometric_estimate else None)


def geometric_translation_m(origin: str, rep_origin: np.ndarray, destination: str,
                            rep_destination: np.ndarray) -> float | None:
    """Forward pelvis motion implied by the limbs in contact in both poses (None if no shared limb
    or the estimate is not positive). ``rep_*``: (12,) LF, RF, LH, RH xyz rel. pelvis, body frame."""
    shared = support_limbs(token_support(origin)) & support_limbs(token_support(destination))
    if not shared:
        return None
    moves = []
    for limb in sorted(shared):
        k = 3 * LIMBS.index(limb)
        moves.append(float(rep_origin[k] - rep_destination[k]))
    est = float(np.mean(moves))
    return est if est > 0 else None
