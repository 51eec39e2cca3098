"""The closed loop: segment a synthesised motion as the prepare stage does and compare with the plan.

- :func:`resegment`: the project's own contact detector, support segmentation and shape-pose
  classification (:func:`motionlm.prepare.segment_and_sample` under the segmentation settings,
  then ``catalogue.classify_samples``): the token sequence the corpus would hold for the motion.
- :func:`token_accuracy`: ``1 - edit_distance(planned, resegmented) / len(planned)`` with the
  Levenshtein distance (unit cost per substituted, inserted or deleted token), clipped at 0: a
  token sequence that is shorter or longer by one pose loses one pose's worth of accuracy, a
  shape pose classified as another of its support pose counts as one substitution.
  :func:`support_sequence` is the support poses of a token sequence (compared exactly).
- :func:`motion_checks`: the physical checks of a synthesised motion: how far a held contact
  point drifts during its hold (``contacts_truth``), how much any bone's length varies, how far
  a hand gets beyond the arm's reach from its shoulder.
- :func:`support_durations_s`: the mean duration of each support pose in a corpus (its intervals'
  ``end_s - start_s``), the first and last interval of every sentence (standing) left out.
"""

from __future__ import annotations

from collections import defaultdict
from typing import Mapping, Sequence

import numpy as np

from motionlm.corpus import PoseCorpus
from motionlm.errors import ConfigError
from motionlm.motion.export import contact_intervals_s
from motionlm.motion.record import LIMBS, Motion
from motionlm.prepare import SegmentationSettings, segment_and_sample
from motionlm.segmentation.shapes import ShapePoseCatalogue
from motionlm.segmentation.taxonomy import token_support


def _settings(settings: SegmentationSettings | Mapping | None) -> SegmentationSettings:
    if settings is None:
        return SegmentationSettings()
    return settings if isinstance(settings, SegmentationSettings) else SegmentationSettings.from_dict(settings)


def resegment(motion: Motion, catalogue: ShapePoseCatalogue, settings: SegmentationSettings | Mapping | None = None
              ) -> list[str]:
    """The tokens the prepare stage gives ``motion``: contacts, support intervals (``settings``,
    default conf/segmentation/default.yaml's), and each interval's shape pose in ``catalogue``."""
    _, seg = segment_and_sample(motion, _settings(settings))
    return catalogue.classify_samples(seg.samples)


def closed_loop(motion: Motion, catalogue: ShapePoseCatalogue, planned: Sequence[str],
                settings: SegmentationSettings | Mapping | None = None) -> dict:
    """The closed loop of one synthesised motion: ``resegmented_tokens`` (:func:`resegment`),
    ``token_accuracy`` against ``planned``, ``support_exact`` (the support-pose sequences are
    equal), the physical checks of :func:`motion_checks`, and ``contacts_s`` (limb -> the
    detector's contact intervals, :func:`motionlm.motion.export.contact_intervals_s`, as the corpus
    export writes them)."""
    tracks, seg = segment_and_sample(motion, _settings(settings))
    got = catalogue.classify_samples(seg.samples)
    return {"resegmented_tokens": list(got), "token_accuracy": token_accuracy(planned, got),
            "support_exact": support_sequence(got) == support_sequence(planned), **motion_checks(motion),
            "contacts_s": contact_intervals_s(tracks.times_s, tracks.tracks)}


def edit_distance(a: Sequence[str], b: Sequence[str]) -> int:
    """Levenshtein distance between two token sequences (unit costs)."""
    prev = list(range(len(b) + 1))
    for i, x in enumerate(a, start=1):
        cur = [i] + [0] * len(b)
        for j, y in enumerate(b, start=1):
            cur[j] = min(prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (x != y))
        prev = cur
    return prev[-1]


def token_accuracy(planned: Sequence[str], resegmented: Sequence[str]) -> float:
    """``max(0, 1 - edit_distance / len(planned))`` (module docstring); 1.0 for an exact match."""
    if not planned:
        raise ConfigError("token_accuracy: the planned sequence is empty")
    return max(0.0, 1.0 - edit_distance(planned, resegmented) / len(planned))


def support_sequence(tokens: Sequence[str]) -> list[str]:
    """The support pose of every token ('LFRF_3' -> 'LFRF')."""
    return [token_support(t) for t in tokens]


def support_durations_s(corpus: PoseCorpus) -> dict[str, float]:
    """Support pose -> mean interval duration (s) over the corpus's sentences, their first and
    last interval (standing at the ends of a walk) left out; sentences without times are
    skipped. Raises ConfigError when no sentence has times (a corpus read from SRILM text)."""
    acc: dict[str, list[float]] = defaultdict(list)
    for s in corpus.sentences:
        d = np.asarray(s.end_s) - np.asarray(s.start_s)
        for k in range(1, len(s.tokens) - 1):
            if np.isfinite(d[k]) and d[k] > 0:
                acc[token_support(s.tokens[k])].append(float(d[k]))
    if not acc:
        raise ConfigError("support_durations_s: the corpus has no interval times (a corpus read from SRILM text "
                          "has none: use the JSON corpus of a prepare run)")
    return {sup: float(np.mean(v)) for sup, v in sorted(acc.items())}


def motion_checks(motion: Motion) -> dict[str, float]:
    """Physical checks of a motion with a skeleton and ``contacts_truth``:

    - ``contact_drift_m``: the largest distance of a limb's contact from where its hold began, over
      every frame of every hold; a foot's contact is its sole point or, when that moved more, the
      ball of the foot (skeleton joint ``toe_L``/``toe_R``): a foot that raises its heel before
      toe-off rolls over its ball, which stays put while the sole point rises;
    - ``bone_length_range_m``: the largest (max - min) of a bone's length over the frames;
    - ``reach_excess_m``: the largest hand-to-shoulder distance beyond ``meta["arm_length_m"]``
      (<= 0: every hand within reach).
    """
    if motion.skeleton is None or motion.contacts_truth is None:
        raise ConfigError("motion_checks: the motion needs a skeleton and contacts_truth (a synthesised motion has both)")
    sk = motion.skeleton
    names = list(sk.names)
    drift = 0.0
    for limb in LIMBS:
        track = np.asarray(motion.contacts_truth.get(limb, np.zeros(motion.n_frames, bool)), dtype=np.int8)
        d = np.diff(np.concatenate(([0], track, [0])))
        p = motion.points_world_m[limb]
        ball_name = {"LF": "toe_L", "RF": "toe_R"}.get(limb)
        ball = sk.p_world_m[:, names.index(ball_name)] if ball_name in names else None
        for a, b in zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1)):
            moved = np.linalg.norm(p[a:b] - p[a], axis=1)
            if ball is not None:  # a foot rolling over its ball keeps the ball in place
                moved = np.minimum(moved, np.linalg.norm(ball[a:b] - ball[a], axis=1))
            drift = max(drift, float(np.max(moved)))
    lengths = [np.linalg.norm(sk.p_world_m[:, j] - sk.p_world_m[:, p], axis=1) for j, p in enumerate(sk.parents) if p >= 0]
    bone = max(float(np.ptp(v)) for v in lengths) if lengths else 0.0
    reach = -np.inf
    arm = motion.meta.get("arm_length_m")
    if arm is not None and "shoulder_L" in names:
        for side in ("L", "R"):
            dist = np.linalg.norm(sk.p_world_m[:, names.index(f"hand_{side}")] - sk.p_world_m[:, names.index(f"shoulder_{side}")], axis=1)
            reach = max(reach, float(np.max(dist)) - float(arm))
    return {"contact_drift_m": drift, "bone_length_range_m": bone, "reach_excess_m": reach}


__all__ = ["closed_loop", "edit_distance", "motion_checks", "resegment", "support_durations_s", "support_sequence", "token_accuracy"]
