"""Support-pose segmentation: maximal intervals of constant support pose, with a minimum duration.

The support pose at a frame is the set of limbs in contact, named by
:func:`motionlm.segmentation.taxonomy.support_name` (``LF``, ``LFRF``, ``LFRFRH``, ...). A motion
becomes the list of maximal runs of equal support pose, covering every frame in order.

Minimum-duration filter: while some interval is shorter than ``min_duration_s`` (and more than one
interval remains), the shortest one (the earliest among equals) is merged into a neighbour:
- if both neighbours have the same support pose, all three become one interval of that pose (so
  the result never holds two equal neighbours);
- otherwise it joins the longer neighbour (the previous one on a tie), whose pose it takes;
- the first / last interval joins its only neighbour.
Merging never produces two equal neighbours, because neighbours differed before the merge.

No support (flight, ``NONE``) and hands-only supports (``LH``, ``RH``, ``LHRH``) are not Table I
families. ``unsupported="keep"`` (the default) keeps them as intervals named that way, so the
intervals always describe the contacts; ``unsupported="merge"`` merges every interval without a
foot into a neighbour like a too-short one (the corpus then holds only Table I families, unless
the whole motion lacks foot support, in which case one interval remains).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from motionlm.errors import ConfigError, InvalidRecordError
from motionlm.motion.record import Motion
from motionlm.segmentation.contacts import ContactConfig, ContactTracks, _runs, detect_contacts
from motionlm.segmentation.taxonomy import support_limbs


@dataclass(frozen=True, kw_only=True)
class SupportInterval:
    """One maximal stretch of constant support pose.

    support: the support-pose name ('LFRF', 'NONE', ...).
    start_index, end_index: frames [start_index, end_index) (end exclusive).
    start_s: time of the first frame; end_s: time of the first frame of the next interval (for the
        last interval, the last frame's time plus one median frame step).
    mid_index: the middle frame, (start_index + end_index) // 2: the paper's "middle point
        between when the current support pose is first detected and when the next one is".
    """

    support: str
    start_index: int
    end_index: int
    start_s: float
    end_s: float
    mid_index: int

    def __post_init__(self) -> None:
        if not 0 <= self.start_index < self.end_index:
            raise InvalidRecordError(
                f"SupportInterval {self.support}: need 0 <= start_index < end_index, got [{self.start_index}, {self.end_index})")
        if not self.start_index <= self.mid_index < self.end_index:
            raise InvalidRecordError(f"SupportInterval {self.support}: mid_index {self.mid_index} outside "
                                     f"[{self.start_index}, {self.end_index})")
        support_limbs(self.support)  # raises UnknownTokenError for a malformed name

    @property
    def duration_s(self) -> float:
        return self.end_s - self.start_s

    @property
    def n_frames(self) -> int:
        return self.end_index - self.start_index


def _boundary_times_s(times_s: np.ndarray) -> np.ndarray:
    """(T+1,) boundary times: frame i spans [b[i], b[i+1]); b[T] = last time + median step."""
    step = float(np.median(np.diff(times_s))) if times_s.size > 1 else 0.0
    return np.concatenate([times_s, [times_s[-1] + step]])


@dataclass(frozen=True, kw_only=True)
class SupportSettings:
    """The support-interval filter of the prepare stage (conf/segmentation/default.yaml, key
    ``support``): intervals shorter than ``min_duration_s`` merge into a neighbour; ``unsupported``:
    keep | merge (intervals without a foot: flight, hands only; see the module docstring)."""

    min_duration_s: float = 0.05
    unsupported: str = "keep"

    def __post_init__(self) -> None:
        if not self.min_duration_s >= 0:
            raise ConfigError(f"segmentation.support.min_duration_s must be >= 0, got {self.min_duration_s}")
        if self.unsupported not in ("keep", "merge"):
            raise ConfigError(f"segmentation.support.unsupported must be 'keep' or 'merge', got {self.unsupported!r}")


def segment_support(motion: Motion | None, tracks: ContactTracks, *, min_duration_s: float = 0.0,
                    unsupported: str = "keep") -> list[SupportInterval]:
    """Maximal intervals of constant support pose, after the minimum-duration filter.

    motion: the motion the tracks belong to (used to check the frame count; may be None).
    tracks: from :func:`motionlm.segmentation.contacts.detect_contacts` (or ground truth).
    min_duration_s: intervals shorter than this are merged into a neighbour (module docstring).
    unsupported: 'keep' or 'merge' (what happens to intervals without a foot; module docstring).
    """
    if unsupported not in ("keep", "merge"):
        raise ConfigError(f"segment_support: unsupported must be 'keep' or 'merge', got {unsupported!r}")
    if min_duration_s < 0:
        raise ConfigError(f"segment_support: min_duration_s must be >= 0, got {min_duration_s}")
    if motion is not None and motion.n_frames != tracks.n_frames:
        raise InvalidRecordError(
            f"segment_support: the motion has {motion.n_frames} frames but the contact tracks {tracks.n_frames}; "
            "detect the contacts on this motion")
    times = tracks.times_s
    bounds = _boundary_times_s(times)
    names = tracks.support_names()
    runs = [[s, e, str(v)] for s, e, v in _runs(names)]

    def duration(run) -> float:
        return float(bounds[run[1]] - bounds[run[0]])

    def has_foot(support: str) -> bool:
        return bool(support_limbs(support) & {"LF", "RF"})

    def too_short(run) -> bool:
        return duration(run) < min_duration_s - 1e-9 or (unsupported == "merge" and not has_foot(run[2]))

    while len(runs) > 1:
        candidates = [i for i, r in enumerate(runs) if too_short(r)]
        if not candidates:
            break
        # unsupported intervals go first only when they are not too short anyway: order by duration
        i = min(candidates, key=lambda j: (duration(runs[j]), j))
        prev = runs[i - 1] if i > 0 else None
        nxt = runs[i + 1] if i + 1 < len(runs) else None
        if unsupported == "merge" and not has_foot(runs[i][2]):
            # never let an unsupported neighbour absorb it when a supported one exists
            if prev is not None and not has_foot(prev[2]) and nxt is not None and has_foot(nxt[2]):
                prev = None
            elif nxt is not None and not has_foot(nxt[2]) and prev is not None and has_foot(prev[2]):
                nxt = None
        if prev is not None and nxt is not None and prev[2] == nxt[2]:
            runs[i - 1:i + 2] = [[prev[0], nxt[1], prev[2]]]
        elif nxt is None or (prev is not None and duration(prev) >= duration(nxt)):
            runs[i - 1:i + 1] = [[prev[0], runs[i][1], prev[2]]]
        else:
            runs[i:i + 2] = [[runs[i][0], nxt[1], nxt[2]]]
    return [
        SupportInterval(support=sup, start_index=s, end_index=e, start_s=float(bounds[s]), end_s=float(bounds[e]),
                        mid_index=(s + e) // 2)
        for s, e, sup in runs
    ]


def frame_supports(intervals: list[SupportInterval], n_frames: int) -> np.ndarray:
    """(T,) the support pose each frame is assigned to by ``intervals`` (inverse of segmentation)."""
    out = np.full(n_frames, "", dtype=object)
    for iv in intervals:
        out[iv.start_index:iv.end_index] = iv.support
    return out


def segment_motion(motion: Motion, contact_cfg: ContactConfig | None = None, *, min_duration_s: float = 0.0,
                   unsupported: str = "keep") -> tuple[ContactTracks, list[SupportInterval]]:
    """detect_contacts then segment_support, in one call: returns (tracks, intervals)."""
    tracks = detect_contacts(motion, contact_cfg)
    return tracks, segment_support(motion, tracks, min_duration_s=min_duration_s, unsupported=unsupported)
