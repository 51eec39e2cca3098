"""Per-limb contact detection from the distance to the allowed surfaces and the point speed.

A point (``"LF"`` or an extra contact point ``"LF/heel"``, ``"LF/toe"``, ...) *enters* contact when
it is within ``enter_distance_m`` of an allowed surface **and** slower than ``enter_speed_m_s``; it
*leaves* contact when it is farther than ``leave_distance_m`` **or** faster than
``leave_speed_m_s`` (hysteresis: between the two pairs of thresholds it keeps its state). A limb is
in contact when any of its points is. Contacts and gaps shorter than their minimum durations are
then removed (short gaps are filled first, then short contacts dropped).

The paper (and its reference [1]) uses distance and velocity but publishes no thresholds: ours are
assumptions, validated against the force plates of the OpenSim walk (see docs/segmentation.md):

- feet touch ``floor`` and ``beam``; hands touch ``handrail``, ``table`` and ``floor``
  (configurable per limb kind);
- a resting foot shows a small speed (marker noise, rolling over heel and toe) and a height within
  a couple of centimetres of the surface (gait-facts.md, "Measurement");
- marker-based points sit above the sole by an unknown offset (an OpenSim heel marker rests about
  20-40 mm above the floor, a toe marker about 55 mm; the wrist of the retargeted DeepMimic crawl
  hovers 10-15 cm above the floor while the hand is planted). With ``calibrate_offsets`` the detector
  estimates each point's resting distance as a low percentile of its distance over the frames in
  which it is slow, clipped to ``[0, max_offset_m]``, and subtracts it; a point whose resting
  distance exceeds ``max_offset_m + leave_distance_m`` is not resting on anything and gets no
  offset (a free hand). Sole points that are exact (the synthetic generator,
  MMM kinematics) get an offset of about zero;
- speed is the norm of the central-difference velocity, smoothed by a centred moving average over
  ``speed_window_s``;
- *planted rule* (hands by default, ``planted_hold_s`` > 0): a hand in contact may turn about its
  contact point (a cartwheel, a roll, a hand stand), so its centre moves faster than the speed
  limits while the palm rests. A point within ``enter_distance_m`` of a ``planted_surfaces``
  surface (the floor by default) for at least ``planted_hold_s`` that moves at most
  ``planted_radius_m`` horizontally from its median position over that time is in contact
  whatever its speed. A point that is never slow then takes its resting offset from all its
  frames. Handrails and tables are left to the speed rule (a hand sliding along a rail is not
  planted), so the synthetic corpus's contacts are unchanged.

Everything is vectorised over frames; the only loops run over limbs, points and surfaces.
"""

from __future__ import annotations

import math

from dataclasses import asdict, dataclass, field
from typing import Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from motionlm.errors import ConfigError, InvalidRecordError, ShapeError
from motionlm.motion.record import LIMBS, SURFACE_KINDS, Motion
from motionlm.segmentation.taxonomy import support_name

FEET: tuple[str, ...] = ("LF", "RF")
HANDS: tuple[str, ...] = ("LH", "RH")


@dataclass(frozen=True, kw_only=True)
class LimbContactConfig:
    """Thresholds for one kind of limb (feet or hands).

    planted_hold_s, planted_radius_m, planted_surfaces: the planted rule (module docstring): a
    point that stays within ``enter_distance_m`` of a ``planted_surfaces`` surface for at least
    ``planted_hold_s`` while moving at most ``planted_radius_m`` along it is in contact whatever
    its speed (0 s: off).
    """

    surfaces: tuple[str, ...]
    enter_distance_m: float
    leave_distance_m: float
    enter_speed_m_s: float
    leave_speed_m_s: float
    max_offset_m: float
    planted_hold_s: float = 0.0
    planted_radius_m: float = 0.10
    planted_surfaces: tuple[str, ...] = ("floor",)

    def __post_init__(self) -> None:
        object.__setattr__(self, "surfaces", tuple(self.surfaces))
        object.__setattr__(self, "planted_surfaces", tuple(self.planted_surfaces))
        bad = [s for s in self.planted_surfaces if s not in SURFACE_KINDS]
        if bad:
            raise ConfigError(f"planted_surfaces {bad} are not surface kinds; choose from {SURFACE_KINDS}")
        if self.planted_hold_s < 0 or self.planted_radius_m < 0:
            raise ConfigError(f"planted_hold_s ({self.planted_hold_s}) and planted_radius_m ({self.planted_radius_m}) "
                              "must be >= 0 (planted_hold_s 0 turns the planted rule off)")
        bad = [s for s in self.surfaces if s not in SURFACE_KINDS]
        if bad:
            raise ConfigError(f"contact surfaces {bad} are not surface kinds; choose from {SURFACE_KINDS}")
        if not (self.enter_distance_m >= 0.0 and math.isfinite(self.leave_distance_m)):
            raise ConfigError(
                f"enter_distance_m ({self.enter_distance_m}) must be >= 0 and leave_distance_m "
                f"({self.leave_distance_m}) finite (a negative distance would never enter contact)")
        if not self.enter_distance_m <= self.leave_distance_m:
            raise ConfigError(
                f"enter_distance_m ({self.enter_distance_m}) must not exceed leave_distance_m "
                f"({self.leave_distance_m}): hysteresis leaves contact farther out than it enters")
        if not 0.0 <= self.enter_speed_m_s <= self.leave_speed_m_s:
            raise ConfigError(
                f"need 0 <= enter_speed_m_s ({self.enter_speed_m_s}) <= leave_speed_m_s ({self.leave_speed_m_s})")
        if self.max_offset_m < 0:
            raise ConfigError(f"max_offset_m must be >= 0, got {self.max_offset_m}")


def _default_feet() -> LimbContactConfig:
    return LimbContactConfig(surfaces=("floor", "beam"), enter_distance_m=0.03, leave_distance_m=0.05,
                             enter_speed_m_s=0.5, leave_speed_m_s=1.0, max_offset_m=0.06)


def _default_hands() -> LimbContactConfig:
    return LimbContactConfig(surfaces=("handrail", "table", "floor"), enter_distance_m=0.04,
                             leave_distance_m=0.07, enter_speed_m_s=0.3, leave_speed_m_s=0.6,
                             max_offset_m=0.15, planted_hold_s=0.15)


@dataclass(frozen=True, kw_only=True)
class ContactConfig:
    """All thresholds of the contact detector (conf/segmentation/default.yaml, key ``contacts``).

    feet, hands: per-limb-kind thresholds (see :class:`LimbContactConfig`).
    speed_window_s: width of the centred moving average applied to the point speed (0: none).
    min_contact_duration_s: contacts shorter than this are dropped.
    min_gap_duration_s: gaps (between two contacts of one limb) shorter than this are filled.
    calibrate_offsets: subtract each point's estimated resting distance (marker offset).
    offset_percentile: the percentile of a point's distance over its slow frames used as offset.
    """

    feet: LimbContactConfig = field(default_factory=_default_feet)
    hands: LimbContactConfig = field(default_factory=_default_hands)
    speed_window_s: float = 0.03
    min_contact_duration_s: float = 0.06
    min_gap_duration_s: float = 0.06
    calibrate_offsets: bool = True
    offset_percentile: float = 10.0

    def __post_init__(self) -> None:
        for name in ("speed_window_s", "min_contact_duration_s", "min_gap_duration_s"):
            if getattr(self, name) < 0:
                raise ConfigError(f"ContactConfig.{name} must be >= 0, got {getattr(self, name)}")
        if not 0.0 <= self.offset_percentile <= 100.0:
            raise ConfigError(f"ContactConfig.offset_percentile must be in [0, 100], got {self.offset_percentile}")

    def for_limb(self, limb: str) -> LimbContactConfig:
        return self.feet if limb in FEET else self.hands

    @classmethod
    def from_dict(cls, d: Mapping | None) -> "ContactConfig":
        """Build from a plain mapping (a resolved Hydra node); ``feet``/``hands`` given in part keep
        the other thresholds' defaults; a wrong type or an unknown key raises ConfigError naming it."""
        from motionlm._config import build

        return build(cls, d, where="segmentation.contacts")

    def to_dict(self) -> dict:
        d = asdict(self)
        for key in ("feet", "hands"):
            d[key]["surfaces"] = list(d[key]["surfaces"])
        return d


@dataclass(frozen=True, eq=False, kw_only=True)
class ContactTracks:
    """Per-limb contact tracks of one motion.

    times_s: (T,).
    tracks: limb -> (T,) bool, for every limb in LIMBS.
    surface: limb -> (T,) str, the name of the surface touched ('' where not in contact).
    offsets_m: point name -> the resting offset subtracted from its distance (calibration).
    """

    times_s: NDArray[np.float64]
    tracks: Mapping[str, NDArray[np.bool_]]
    surface: Mapping[str, NDArray[np.str_]] = field(default_factory=dict)
    offsets_m: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        times = np.array(self.times_s, dtype=np.float64)
        if times.ndim != 1:
            raise ShapeError(f"ContactTracks.times_s: expected shape (T,), got {times.shape}")
        times.flags.writeable = False
        object.__setattr__(self, "times_s", times)
        T = times.shape[0]
        missing = [limb for limb in LIMBS if limb not in self.tracks]
        if missing:
            raise InvalidRecordError(f"ContactTracks.tracks lacks limb(s) {missing}; need all of {LIMBS}")
        tracks, surfaces = {}, {}
        for limb in LIMBS:
            tr = np.array(self.tracks[limb], dtype=bool)
            if tr.shape != (T,):
                raise ShapeError(f"ContactTracks.tracks[{limb!r}]: expected shape ({T},), got {tr.shape}")
            tr.flags.writeable = False
            tracks[limb] = tr
            su = np.array(self.surface.get(limb, np.where(tr, "?", "")), dtype=str)
            if su.shape != (T,):
                raise ShapeError(f"ContactTracks.surface[{limb!r}]: expected shape ({T},), got {su.shape}")
            su.flags.writeable = False
            surfaces[limb] = su
        object.__setattr__(self, "tracks", tracks)
        object.__setattr__(self, "surface", surfaces)
        object.__setattr__(self, "offsets_m", dict(self.offsets_m))

    @classmethod
    def from_bool(cls, times_s: NDArray[np.float64], tracks: Mapping[str, Sequence[bool]]) -> "ContactTracks":
        """Tracks given directly (ground truth, tests); limbs absent from ``tracks`` are never in contact."""
        T = len(times_s)
        unknown = sorted(set(tracks) - set(LIMBS))
        if unknown:
            raise InvalidRecordError(f"ContactTracks.from_bool: unknown limb(s) {unknown}; limbs are {LIMBS}")
        full = {limb: np.asarray(tracks.get(limb, np.zeros(T, bool)), dtype=bool) for limb in LIMBS}
        return cls(times_s=times_s, tracks=full)

    @property
    def n_frames(self) -> int:
        return int(self.times_s.shape[0])

    def support_names(self) -> NDArray[np.str_]:
        """(T,) the support-pose name at every frame ('NONE' where nothing is in contact)."""
        code = np.zeros(self.n_frames, dtype=np.int64)
        for bit, limb in enumerate(LIMBS):
            code |= self.tracks[limb].astype(np.int64) << bit
        names = np.array([support_name(limb for b, limb in enumerate(LIMBS) if c >> b & 1) for c in range(16)])
        return names[code]

    def intervals(self, limb: str) -> list[tuple[int, int]]:
        """Contact intervals of ``limb`` as (start_index, end_index exclusive)."""
        if limb not in self.tracks:
            raise InvalidRecordError(f"unknown limb {limb!r}; limbs are {LIMBS}")
        return [(int(s), int(e)) for s, e, v in _runs(self.tracks[limb]) if v]

    def events_s(self, limb: str) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(onset times, offset times) of ``limb``'s contacts; a contact running at the first/last
        frame has no onset/offset there (the recording cuts it, it did not start or end)."""
        if limb not in self.tracks:
            raise InvalidRecordError(f"unknown limb {limb!r}; limbs are {LIMBS}")
        tr = self.tracks[limb].astype(np.int8)
        d = np.diff(tr)
        on = np.flatnonzero(d == 1) + 1
        off = np.flatnonzero(d == -1) + 1
        # an event happens between two frames: report the first frame of the new state
        return self.times_s[on], self.times_s[off]


# --------------------------------------------------------------------------------------------
# Vectorised building blocks
# --------------------------------------------------------------------------------------------


def _runs(x: NDArray) -> list[tuple[int, int, object]]:
    """Run-length encoding: [(start, end exclusive, value)]."""
    x = np.asarray(x)
    if x.size == 0:
        return []
    change = np.flatnonzero(x[1:] != x[:-1]) + 1
    starts = np.concatenate([[0], change])
    ends = np.concatenate([change, [x.size]])
    return [(int(s), int(e), x[s].item()) for s, e in zip(starts, ends)]


def _forward_fill(values: NDArray, where: NDArray[np.bool_], default) -> NDArray:
    """(T,): at each frame, ``values`` at the latest frame up to it where ``where`` holds
    (``default`` before the first such frame)."""
    last = np.maximum.accumulate(np.where(where, np.arange(where.shape[0]), -1))
    return np.where(last >= 0, values[np.maximum(last, 0)], default)


def hysteresis(enter: NDArray[np.bool_], leave: NDArray[np.bool_], *, initial: bool = False) -> NDArray[np.bool_]:
    """Two-threshold state: True from a frame where ``enter`` holds until a frame where ``leave``
    holds; frames where neither holds keep the previous state. ``enter & leave`` must be empty.

    enter, leave: (T,) bool. Returns (T,) bool.
    """
    return _forward_fill(enter, enter | leave, initial).astype(bool)


def _frame_durations_s(times_s: NDArray[np.float64]) -> NDArray[np.float64]:
    """Duration each frame stands for: the distance to the next frame (last: the median step)."""
    dt = np.diff(times_s)
    return np.concatenate([dt, [np.median(dt)]])


def remove_short_runs(track: NDArray[np.bool_], times_s: NDArray[np.float64], *, value: bool,
                      min_duration_s: float) -> NDArray[np.bool_]:
    """Flip runs equal to ``value`` lasting less than ``min_duration_s``. Runs of ``False`` that
    touch the ends of the recording are kept (they may be cut, not short)."""
    out = np.array(track, dtype=bool)
    if min_duration_s <= 0 or out.size == 0:
        return out
    dur = _frame_durations_s(times_s)
    cum = np.concatenate([[0.0], np.cumsum(dur)])
    for s, e, v in _runs(out):
        if v != value:
            continue
        if not value and (s == 0 or e == out.size):
            continue
        if cum[e] - cum[s] < min_duration_s - 1e-9:
            out[s:e] = not value
    return out


def point_speed_m_s(p_world_m: NDArray[np.float64], times_s: NDArray[np.float64], *, window_s: float = 0.0) -> NDArray[np.float64]:
    """Speed of a point, (T, 3) -> (T,), central differences then a centred moving average."""
    v = np.gradient(p_world_m, times_s, axis=0)
    speed = np.linalg.norm(v, axis=1)
    if window_s > 0 and speed.size > 2:
        step = float(np.median(np.diff(times_s)))
        n = int(round(window_s / step))
        if n >= 2:
            n |= 1  # odd, so the window is centred
            kernel = np.ones(n)
            num = np.convolve(speed, kernel, mode="same")
            den = np.convolve(np.ones_like(speed), kernel, mode="same")
            speed = num / den
    return speed


def planted(p_world_m: NDArray[np.float64], near: NDArray[np.bool_], times_s: NDArray[np.float64], *,
            hold_s: float, radius_m: float) -> NDArray[np.bool_]:
    """(T,) bool: the runs of ``near`` (a point close to a surface) lasting at least ``hold_s``
    during which the point stays within ``radius_m`` horizontally of its median position there
    (a hand turning about its planted palm), whatever its speed. p_world_m: (T, 3)."""
    out = np.zeros(near.shape, dtype=bool)
    cum = np.concatenate([[0.0], np.cumsum(_frame_durations_s(times_s))])
    for s, e, v in _runs(near):
        if not v or cum[e] - cum[s] < hold_s - 1e-9:
            continue
        xy = p_world_m[s:e, :2]
        if np.max(np.linalg.norm(xy - np.median(xy, axis=0), axis=1)) <= radius_m:
            out[s:e] = True
    return out


def limb_points(motion: Motion, limb: str) -> list[str]:
    """The contact points of a limb: ``limb`` itself and every ``limb/<what>``, sorted."""
    return [limb] + sorted(n for n in motion.points_world_m if n.startswith(limb + "/"))


# --------------------------------------------------------------------------------------------
# The detector
# --------------------------------------------------------------------------------------------


def detect_contacts(motion: Motion, cfg: ContactConfig | None = None) -> ContactTracks:
    """Per-limb contact tracks of ``motion`` (see the module docstring for the rule).

    Surfaces come from ``motion.surfaces``; a limb kind whose allowed surfaces are all absent from
    the motion is never in contact, nor is a limb in ``motion.meta["untracked_limbs"]`` (the
    stand-in hands of a lower-body marker file, see ``motionlm.motion.readers.trc``). Returns :class:`ContactTracks` with, per limb, the (T,) bool
    track and the name of the surface touched.
    """
    cfg = cfg or ContactConfig()
    if not isinstance(cfg, ContactConfig):
        raise ConfigError(f"detect_contacts: cfg must be a ContactConfig, got {type(cfg).__name__}; "
                          "build one with ContactConfig.from_dict(...)")
    times = motion.times_s
    T = motion.n_frames
    tracks: dict[str, NDArray[np.bool_]] = {}
    surface_of: dict[str, NDArray[np.str_]] = {}
    offsets: dict[str, float] = {}
    untracked = set(motion.meta.get("untracked_limbs", ()))  # stand-in points (a lower-body marker set)
    for limb in LIMBS:
        lc = cfg.for_limb(limb)
        surfaces = [s for s in motion.surfaces if s.kind in lc.surfaces] if limb not in untracked else []
        limb_on = np.zeros(T, dtype=bool)
        best_d = np.full(T, np.inf)
        best_s = np.full(T, -1, dtype=np.int64)
        if surfaces:
            for name in limb_points(motion, limb):
                p = motion.points_world_m[name]
                dists = np.stack([s.distance_m(p) for s in surfaces])  # (S, T)
                nearest = np.argmin(dists, axis=0)
                d = dists[nearest, np.arange(T)]
                speed = point_speed_m_s(p, times, window_s=cfg.speed_window_s)
                offset = 0.0
                if cfg.calibrate_offsets and lc.max_offset_m > 0:
                    slow = speed < lc.enter_speed_m_s
                    if not np.any(slow) and lc.planted_hold_s > 0:
                        slow[:] = True  # never slow (a hand turning about its planted palm): it rests where lowest
                    if np.any(slow):
                        rest = float(np.percentile(d[slow], cfg.offset_percentile))
                        # a point resting far beyond any marker offset is not resting on a surface
                        if rest <= lc.max_offset_m + lc.leave_distance_m:
                            offset = float(np.clip(rest, 0.0, lc.max_offset_m))
                offsets[name] = offset
                d = d - offset
                enter = (d < lc.enter_distance_m) & (speed < lc.enter_speed_m_s)
                leave = (d > lc.leave_distance_m) | (speed > lc.leave_speed_m_s)
                on = hysteresis(enter, leave)
                if lc.planted_hold_s > 0:
                    plantable = np.array([s.kind in lc.planted_surfaces for s in surfaces])[nearest]
                    on |= planted(p, (d < lc.enter_distance_m) & plantable, times,
                                  hold_s=lc.planted_hold_s, radius_m=lc.planted_radius_m)
                closer = on & (d < best_d)
                best_d = np.where(closer, d, best_d)
                best_s = np.where(closer, nearest, best_s)
                limb_on |= on
        limb_on = remove_short_runs(limb_on, times, value=False, min_duration_s=cfg.min_gap_duration_s)
        limb_on = remove_short_runs(limb_on, times, value=True, min_duration_s=cfg.min_contact_duration_s)
        names = np.array([s.name for s in surfaces] + [""], dtype=str)
        # frames added by gap filling carry the surface of the preceding contact frame
        fill = _forward_fill(best_s, best_s >= 0, -1)
        surf = np.where(limb_on, names[np.where(fill >= 0, fill, len(surfaces))], "")
        surf = np.where(limb_on & (surf == ""), "?", surf)
        tracks[limb] = limb_on
        surface_of[limb] = surf
    return ContactTracks(times_s=times, tracks=tracks, surface=surface_of, offsets_m=offsets)
