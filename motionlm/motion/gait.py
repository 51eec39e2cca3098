"""Gait analysis of any Motion, real or synthetic: steps, CoM, hand holds, reach, surfaces, bones.

Contacts are an argument (this layer may not import ``motionlm.segmentation``): a mapping limb ->
(T,) bool for ``LF``, ``RF`` (required) and ``LH``, ``RH`` (a missing hand track counts as never
in contact). Pass the detector's tracks (``detect_contacts(motion).tracks``); by default
``motion.contacts_truth`` is used.

Definitions shared by every figure (frames are indices into ``motion.times_s``):

- *Contact run*: a maximal run of contact frames ``[s, e)`` of one limb.
- *Landing* (heel strike): the first frame ``s`` of a foot-contact run with ``s > 0``; a run that
  starts at frame 0 is the standing start, not a landing. *Lift-off*: the end ``e`` of a
  foot-contact run with ``e < T``.
- *Walking part*: from the first lift-off (either foot) to the last landing, ``[a, b]``.
- *Walking direction*: ``forward`` is the unit vector of the CoM's net horizontal displacement
  (last frame minus first); ``lateral`` is horizontal and perpendicular to it, pointing left.
  With less than :data:`MIN_NET_TRAVEL_M` of net travel the direction is undefined and every
  direction-dependent figure is NaN.
- *Step*: two successive landings (in time, any feet) ``f_i < f_{i+1}``; the step's frames are
  ``f_i .. f_{i+1}`` inclusive. *Stride*: two successive landings of the same foot.
- *CoM*: the figures use the CoM low-passed as biomechanics does (:func:`lowpass_zero_phase`:
  zero-phase 4th-order Butterworth at :data:`COM_LOWPASS_HZ`; ``scipy.signal.filtfilt`` where scipy
  is installed, else the same filter's magnitude response applied in the frequency domain). The
  column ``com_filter`` names the path taken.

Every figure is NaN where it does not apply (no steps, no holds, no beam, a joint the skeleton
lacks); a figure is never computed from a substitute joint.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Iterable, Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from motionlm.errors import InvalidRecordError, ShapeError
from motionlm.motion.record import Motion, true_runs

if TYPE_CHECKING:  # pragma: no cover  (pandas is imported where a table is built: not by the plan app)
    import pandas as pd

FEET: tuple[str, str] = ("LF", "RF")
HANDS: tuple[str, str] = ("LH", "RH")

#: Hand-contact runs shorter than this are not holds.
MIN_HOLD_S = 0.1
#: A hand-contact frame is "beyond reach" when the shoulder-hand distance exceeds the arm length by more.
REACH_TOLERANCE_M = 0.001
#: Cut-off of the CoM low-pass filter (Winter's usual choice for gait kinematics).
COM_LOWPASS_HZ = 6.0
COM_LOWPASS_ORDER = 4
#: Below this net horizontal CoM travel the walking direction is undefined.
MIN_NET_TRAVEL_M = 0.1
#: Surfaces a hand holds.
HAND_SURFACE_KINDS: tuple[str, ...] = ("handrail", "table")
#: Bones shorter than this (median) get no relative variation (joints that coincide).
MIN_BONE_LENGTH_M = 1e-3

#: Skeleton joint names per arm role and side, first match wins: synthetic (``shoulder_L``), TRC
#: (``L_shoulder``), DeepMimic (``L_shoulder``, wrist ``LH``), KIT MMM (``LSsegment_joint``), BVH
#: (Mixamo/CMU ``LeftArm``/``LeftForeArm``/``LeftHand``; ASF ``lhumerus``/``lradius``/``lwrist``).
ARM_JOINTS: dict[str, dict[str, tuple[str, ...]]] = {
    side: {
        "shoulder": (f"shoulder_{side}", f"{side}_shoulder", f"{side}_Shoulder", f"{side}Ssegment_joint",
                     f"{word}Arm", f"{side.lower()}humerus"),
        "elbow": (f"elbow_{side}", f"{side}_elbow", f"{side}_Elbow", f"{side}Esegment_joint",
                  f"{word}ForeArm", f"{side.lower()}radius"),
        "wrist": (f"wrist_{side}", f"{side}_wrist", f"{side}_Wrist", f"{side}Wsegment_joint",
                  f"{word}Hand", f"{side.lower()}wrist", f"{side}H"),
        "hand": (f"hand_{side}", f"Hand {side} TCP", f"{side}_hand"),
    }
    for side, word in (("L", "Left"), ("R", "Right"))
}

#: Column order of :func:`gait_table` (the per-motion row of :func:`measure_gait`).
PER_MOTION_COLUMNS: tuple[str, ...] = (
    "motion_id", "task", "direction", "subject_height_m", "beam", "contacts_from",
    "n_frames", "frame_rate_hz", "duration_s",
    "walk_t0_s", "walk_t1_s", "walk_distance_m", "n_steps",
    "step_length_m", "step_time_s", "cadence_steps_per_min", "speed_m_s", "stance_frac",
    "double_support_frac", "step_width_m", "step_width_sd_m",
    "com_bob_m", "com_sway_m", "com_speed_swing", "com_speed_swing_floor", "com_filter",
    "hold_n", "hold_s_median", "hold_travel_m_median", "hold_travel_m_max",
    "arm_length_L_m", "arm_length_R_m", "hand_contact_frames", "reach_beyond_frames",
    "reach_beyond_frac", "reach_max_ratio", "hand_surface_dist_max_m",
    "beam_off_frames", "beam_feet_gap_min_m",
    "bone_var_frac_max", "bone_var_m_max", "bone_var_worst", "bone_var_n_over",
)
#: Columns of :func:`holds`.
HOLD_COLUMNS: tuple[str, ...] = (
    "motion_id", "limb", "t0_s", "t1_s", "hold_s", "travel_m", "reach_grasp", "reach_release",
    "behind_at_release_m", "surface_distance_m_max",
)


# --------------------------------------------------------------------------------------------
# Literature and acceptance bounds
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class LitRange:
    """A literature range of one figure under one condition; ``low``/``high`` None = open side,
    ``low == high`` = an approximate single value. ``source``: the words of gait-facts.md."""

    figure: str
    condition: str  # "level", "slow", "beam", "supported"
    low: float | None
    high: float | None
    source: str

    def text(self) -> str:
        fmt = _fmt_value
        if self.low is not None and self.high is not None:
            return f"≈{fmt(self.figure, self.low)}" if self.low == self.high else \
                f"{fmt(self.figure, self.low)}–{fmt(self.figure, self.high)}"
        if self.low is not None:
            return f"≥ {fmt(self.figure, self.low)}"
        return f"≤ {fmt(self.figure, self.high)}"


#: Literature ranges per figure (from /work/shared/docs/gait-facts.md, quoted in ``source``).
LITERATURE: tuple[LitRange, ...] = (
    LitRange("step_length_m", "level", 0.60, 0.75, "step length about 0.6–0.75 m (stride twice that)"),
    LitRange("cadence_steps_per_min", "level", 100.0, 120.0, "cadence about 100–120 steps per minute"),
    LitRange("speed_m_s", "level", 1.2, 1.4, "Comfortable speed 1.2–1.4 m/s"),
    LitRange("stance_frac", "level", 0.60, 0.60, "Gait cycle: stance about 60 %, swing about 40 %"),
    LitRange("double_support_frac", "level", 0.20, 0.20,
             "two double-support phases of about 10 % each at comfortable speed"),
    LitRange("double_support_frac", "slow", 0.30, None, "longer when walking slowly (30 % and more in total)"),
    LitRange("step_width_m", "level", 0.05, 0.15, "step width 0.05–0.15 m"),
    LitRange("com_bob_m", "level", 0.04, 0.05, "The CoM rises and falls about 4–5 cm per step"),
    LitRange("com_sway_m", "level", 0.03, 0.04, "sways about 3–4 cm sideways, over the stance foot"),
    LitRange("speed_m_s", "beam", 0.3, 0.7, "people walk slower (roughly 0.3–0.7 m/s) with shorter steps"),
    LitRange("step_length_m", "beam", None, 0.60, "people walk slower (roughly 0.3–0.7 m/s) with shorter steps"),
    LitRange("step_width_m", "beam", 0.0, 0.0,
             "place the feet one in front of the other on the beam's line (step width near zero)"),
    LitRange("double_support_frac", "beam", 0.20, None, "and stay longer in double support"),
    LitRange("hold_travel_m_median", "supported", 0.1, 0.7,
             "a hand held on the rail while the CoM moved between about 0.1 and 0.7 m"),
    LitRange("hold_travel_m_max", "supported", 0.1, 0.7,
             "a hand held on the rail while the CoM moved between about 0.1 and 0.7 m"),
    LitRange("reach_max_ratio", "supported", None, 1.0,
             "is released once it falls behind the shoulder near the end of the arm's reach"),
)

#: Acceptance bounds of the corpus (from the issue): name -> (low, high), None = open side.
ACCEPTANCE_BOUNDS: dict[str, tuple[float | None, float | None]] = {
    "reach_beyond_frac": (None, 0.01),
    "bone_var_frac": (None, 0.02),
    "bone_var_m": (None, 0.003),
    "hold_travel_median_m": (0.15, 0.8),
    "hold_travel_p95_m": (None, 1.2),
    "com_speed_swing_floor": (None, 0.45),
    "walk_step_width_sd_m": (0.005, None),
    "timing_twins": (None, 0),
    "hand_surface_dist_m": (None, 0.05),
    "beam_off_frames": (None, 0),
    "beam_feet_gap_min_m": (0.06, None),
    "walk_step_length_m": (0.55, 0.80),
    "walk_cadence_steps_per_min": (80.0, 125.0),
    "walk_double_support_frac": (0.15, 0.32),
    "walk_com_bob_m": (0.025, 0.06),
}
#: The task name of plain level walking.
PLAIN_WALK_TASK = "walk"


# --------------------------------------------------------------------------------------------
# Small helpers
# --------------------------------------------------------------------------------------------


def lowpass_zero_phase(x: NDArray[np.float64], rate_hz: float, cutoff_hz: float = COM_LOWPASS_HZ,
                       order: int = COM_LOWPASS_ORDER) -> tuple[NDArray[np.float64], str]:
    """Zero-phase Butterworth low-pass of ``x`` (T, ...) along axis 0; returns (filtered, method).

    With scipy: ``butter(order, cutoff/(rate/2))`` run forward and back by ``filtfilt`` (odd
    padding). Without scipy: the same digital filter's forward-backward magnitude response
    ``|H|^2 = 1 / (1 + (tan(pi f/rate) / tan(pi cutoff/rate))^(2 order))`` applied to the FFT of
    the signal extended by its odd reflection at both ends (no frame loop; it equals filtfilt's
    steady state). A cut-off at or above Nyquist returns ``x`` unchanged.
    """
    x = np.asarray(x, dtype=np.float64)
    T = x.shape[0]
    if T < 4 or cutoff_hz >= rate_hz / 2:
        return x.copy(), "none"
    try:
        from scipy.signal import butter, filtfilt
    except ImportError:
        pad = T - 1
        ext = np.concatenate([2 * x[:1] - x[pad:0:-1], x, 2 * x[-1:] - x[-2:-pad - 2:-1]], axis=0)
        n = ext.shape[0]
        f = np.fft.rfftfreq(n, d=1.0 / rate_hz)
        with np.errstate(divide="ignore", over="ignore"):
            ratio = np.tan(np.pi * np.minimum(f, rate_hz / 2 * (1 - 1e-12)) / rate_hz) / np.tan(np.pi * cutoff_hz / rate_hz)
            h2 = 1.0 / (1.0 + ratio ** (2 * order))
        spec = np.fft.rfft(ext, axis=0) * h2.reshape((-1,) + (1,) * (x.ndim - 1))
        return np.fft.irfft(spec, n=n, axis=0)[pad:pad + T], f"butterworth{order} {cutoff_hz:g} Hz zero-phase (numpy FFT)"
    b, a = butter(order, cutoff_hz / (rate_hz / 2))
    return filtfilt(b, a, x, axis=0, padlen=min(3 * max(len(a), len(b)), T - 1)), \
        f"butterworth{order} {cutoff_hz:g} Hz filtfilt (scipy)"


def _median(values: Sequence[float] | NDArray) -> float:
    v = np.asarray(values, dtype=np.float64)
    v = v[np.isfinite(v)]
    return float(np.median(v)) if v.size else math.nan


def _max(values: Sequence[float] | NDArray) -> float:
    v = np.asarray(values, dtype=np.float64)
    v = v[np.isfinite(v)]
    return float(np.max(v)) if v.size else math.nan


def _resolve_contacts(motion: Motion, contacts: Mapping[str, Any] | None) -> tuple[dict[str, NDArray[np.bool_]], str]:
    src = "argument"
    if contacts is None:
        if motion.contacts_truth is None:
            raise InvalidRecordError(
                f"measure_gait: motion {motion.meta.get('source', '?')!r} has no contacts_truth and no contacts were "
                "passed; pass contacts=detect_contacts(motion).tracks (motionlm.segmentation.contacts)")
        valid = motion.meta.get("contacts_truth_valid")
        if isinstance(valid, Mapping) and any(not np.all(np.asarray(v, dtype=bool)) for v in valid.values()):
            n_ok = {limb: int(np.sum(np.asarray(v, dtype=bool))) for limb, v in valid.items()}
            raise InvalidRecordError(
                f"measure_gait: the contacts_truth of {motion.meta.get('source', '?')!r} is valid on only {n_ok} of "
                f"{motion.n_frames} frames (force plates); pass contacts=detect_contacts(motion).tracks, or the truth "
                "explicitly if you mean it")
        contacts = motion.contacts_truth
        src = "contacts_truth"
    if hasattr(contacts, "tracks") and not isinstance(contacts, Mapping):
        contacts = contacts.tracks  # a ContactTracks
    missing = [f for f in FEET if f not in contacts]
    if missing:
        raise InvalidRecordError(
            f"measure_gait: contacts ({src}) lack the foot track(s) {missing}; they have {sorted(contacts)}. "
            "Pass contacts=detect_contacts(motion).tracks, which has every limb")
    T = motion.n_frames
    out: dict[str, NDArray[np.bool_]] = {}
    for limb in FEET + HANDS:
        if limb not in contacts:
            out[limb] = np.zeros(T, dtype=bool)
            continue
        track = np.asarray(contacts[limb])
        if track.shape != (T,):
            raise ShapeError(f"measure_gait: contacts[{limb!r}] has shape {track.shape}; expected ({T},), one flag per frame")
        out[limb] = track.astype(bool)
    return out, src


def _joint_index(names: Sequence[str], candidates: Sequence[str]) -> int | None:
    lookup = {n: i for i, n in enumerate(names)}
    return next((lookup[c] for c in candidates if c in lookup), None)


# --------------------------------------------------------------------------------------------
# The analysis of one motion
# --------------------------------------------------------------------------------------------


@dataclass
class _Arm:
    shoulder_m: NDArray[np.float64] | None  # (T, 3)
    hand_m: NDArray[np.float64]  # (T, 3) the Motion's hand point
    length_m: float  # NaN where a joint is missing


class _Gait:
    """What every figure of one motion shares: contacts, events, direction, filtered CoM, arms."""

    def __init__(self, motion: Motion, contacts: Mapping[str, Any] | None, motion_id: str | None) -> None:
        self.motion = motion
        self.motion_id = motion_id if motion_id is not None else motion.meta.get("source")
        self.contacts, self.contacts_from = _resolve_contacts(motion, contacts)
        self.T = motion.n_frames
        self.t = motion.times_s
        dt = float(np.median(np.diff(self.t)))
        self.t_end = np.append(self.t[1:], self.t[-1] + dt)  # end time of each frame
        self.runs = {limb: true_runs(self.contacts[limb]) for limb in FEET + HANDS}
        # landings (frame, foot index) sorted in time, and lift-offs
        land = [(int(s), k) for k, foot in enumerate(FEET) for s in self.runs[foot][0] if s > 0]
        self.landings = sorted(land)
        self.liftoffs = sorted(int(e) for foot in FEET for e in self.runs[foot][1] if e < self.T)
        self.a = self.liftoffs[0] if self.liftoffs else None
        self.b = self.landings[-1][0] if self.landings else None
        if self.a is not None and self.b is not None and self.b <= self.a:
            self.a = self.b = None
        # direction
        com = motion.com_world_m
        disp = com[-1, :2] - com[0, :2]
        norm = float(np.hypot(*disp))
        if norm >= MIN_NET_TRAVEL_M:
            u = disp / norm
            self.fwd = np.array([u[0], u[1], 0.0])
            self.lat = np.array([-u[1], u[0], 0.0])
        else:
            self.fwd = self.lat = None
        self.com_f, self.com_filter = lowpass_zero_phase(com, motion.frame_rate_hz)
        self.hand_surfaces = [s for s in motion.surfaces if s.kind in HAND_SURFACE_KINDS]
        self.beams = [s for s in motion.surfaces if s.kind == "beam" and s.shape == "box"]
        self.arms = {side: self._arm(side) for side in "LR"}

    # ---- arms -------------------------------------------------------------------------------
    def _arm(self, side: str) -> _Arm:
        hand = self.motion.points_world_m[f"{side}H"]
        sk = self.motion.skeleton
        if sk is None:
            return _Arm(None, hand, math.nan)
        roles = ARM_JOINTS[side]
        idx = {role: _joint_index(sk.names, roles[role]) for role in ("shoulder", "elbow", "wrist", "hand")}
        shoulder = sk.p_world_m[:, idx["shoulder"]] if idx["shoulder"] is not None else None
        if shoulder is None or idx["elbow"] is None or idx["wrist"] is None:
            return _Arm(shoulder, hand, math.nan)
        p = sk.p_world_m
        chain = [p[:, idx["shoulder"]], p[:, idx["elbow"]], p[:, idx["wrist"]],
                 p[:, idx["hand"]] if idx["hand"] is not None else hand]
        seg = np.stack([np.linalg.norm(chain[i + 1] - chain[i], axis=1) for i in range(3)])  # (3, T)
        return _Arm(shoulder, hand, float(np.sum(np.median(seg, axis=1))))

    # ---- projections ------------------------------------------------------------------------
    def along(self, p: NDArray[np.float64], axis: NDArray[np.float64] | None) -> NDArray[np.float64]:
        if axis is None:
            return np.full(p.shape[:-1], np.nan)
        return p @ axis

    def duration_s(self, s: int, e: int) -> float:
        """Duration of frames [s, e)."""
        return float(self.t_end[e - 1] - self.t[s])

    # ---- steps ------------------------------------------------------------------------------
    def step_figures(self) -> dict[str, float]:
        m = self.motion
        pts = {f: m.points_world_m[f] for f in FEET}
        out: dict[str, float] = {}
        lengths, times = [], []
        for (f0, k0), (f1, k1) in zip(self.landings[:-1], self.landings[1:]):
            if k0 != k1:
                d = pts[FEET[k1]][f1] - pts[FEET[k0]][f0]
                lengths.append(float(self.along(d, self.fwd)))
                times.append(float(self.t[f1] - self.t[f0]))
        out["step_length_m"] = _median(lengths)
        out["step_time_s"] = _median(times)
        if self.a is not None:
            a, b = self.a, self.b
            dur = float(self.t[b] - self.t[a])
            n_steps = sum(1 for f, _ in self.landings if a < f <= b)
            both = self.contacts["LF"] & self.contacts["RF"]
            out.update(
                walk_t0_s=float(self.t[a]), walk_t1_s=float(self.t[b]), n_steps=n_steps,
                cadence_steps_per_min=60.0 * n_steps / dur,
                walk_distance_m=float(self.along(m.com_world_m[b] - m.com_world_m[a], self.fwd)),
                double_support_frac=float(np.mean(both[a:b])),
            )
            out["speed_m_s"] = out["walk_distance_m"] / dur
        else:
            out.update(walk_t0_s=math.nan, walk_t1_s=math.nan, n_steps=0, cadence_steps_per_min=math.nan,
                       walk_distance_m=math.nan, double_support_frac=math.nan, speed_m_s=math.nan)
        # stance fraction per cycle (landing to next landing of the same foot)
        stance = []
        for foot in FEET:
            c = np.concatenate(([0], np.cumsum(self.contacts[foot], dtype=np.int64)))
            ls = np.array([f for f, k in self.landings if FEET[k] == foot], dtype=np.int64)
            if ls.size >= 2:
                stance.extend(((c[ls[1:]] - c[ls[:-1]]) / (ls[1:] - ls[:-1])).tolist())
        out["stance_frac"] = _median(stance)
        # step width at mid-stance of successive walking stance runs (not touching the ends)
        mids = sorted((int(s), k, (int(s) + int(e) - 1) // 2) for k, foot in enumerate(FEET)
                      for s, e in zip(*self.runs[foot]) if s > 0 and e < self.T)
        widths = []
        for (_, k0, m0), (_, k1, m1) in zip(mids[:-1], mids[1:]):
            if k0 != k1:
                widths.append(abs(float(self.along(pts[FEET[k1]][m1], self.lat) - self.along(pts[FEET[k0]][m0], self.lat))))
        w = np.asarray(widths)
        w = w[np.isfinite(w)]
        out["step_width_m"] = _median(w)
        out["step_width_sd_m"] = float(np.std(w, ddof=1)) if w.size >= 2 else math.nan
        return out

    # ---- CoM --------------------------------------------------------------------------------
    def com_figures(self) -> dict[str, float]:
        com = self.com_f
        z = com[:, 2]
        lat = self.along(com, self.lat)
        fwd_speed = np.gradient(self.along(com, self.fwd), self.t) if self.fwd is not None else np.full(self.T, np.nan)
        bob, swing = [], []
        for (f0, _), (f1, _) in zip(self.landings[:-1], self.landings[1:]):
            seg = slice(f0, f1 + 1)
            bob.append(float(np.ptp(z[seg])))
            v = fwd_speed[seg]
            mean = float(np.mean(v))
            swing.append(float(np.ptp(v)) / mean if mean > 0 else math.nan)
        sway = []
        for k in range(len(FEET)):
            ls = [f for f, kk in self.landings if kk == k]
            sway.extend(float(np.ptp(lat[f0:f1 + 1])) for f0, f1 in zip(ls[:-1], ls[1:]))
        out = {"com_bob_m": _median(bob), "com_sway_m": _median(sway), "com_speed_swing": _median(swing),
               "com_filter": self.com_filter}
        out["com_speed_swing_floor"] = math.nan if self.beams else out["com_speed_swing"]
        return out

    # ---- hands ------------------------------------------------------------------------------
    def hand_surface_distance_m(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        if not self.hand_surfaces:
            return np.full(p.shape[0], np.nan)
        return np.min(np.abs(np.stack([s.distance_m(p) for s in self.hand_surfaces])), axis=0)

    def hold_rows(self) -> list[dict[str, Any]]:
        rows = []
        com_xy = self.motion.com_world_m[:, :2]
        for limb in HANDS:
            arm = self.arms[limb[0]]
            for s, e in zip(*self.runs[limb]):
                s, e = int(s), int(e)
                hold_s = self.duration_s(s, e)
                if hold_s < MIN_HOLD_S - 1e-9:
                    continue
                last = e - 1
                if arm.shoulder_m is not None and np.isfinite(arm.length_m):
                    grasp = float(np.linalg.norm(arm.shoulder_m[s] - arm.hand_m[s])) / arm.length_m
                    release = float(np.linalg.norm(arm.shoulder_m[last] - arm.hand_m[last])) / arm.length_m
                else:
                    grasp = release = math.nan
                behind = float(self.along(arm.shoulder_m[last] - arm.hand_m[last], self.fwd)) \
                    if arm.shoulder_m is not None else math.nan
                rows.append({
                    "motion_id": self.motion_id, "limb": limb, "t0_s": float(self.t[s]), "t1_s": float(self.t_end[last]),
                    "hold_s": hold_s, "travel_m": float(np.linalg.norm(com_xy[last] - com_xy[s])),
                    "reach_grasp": grasp, "reach_release": release, "behind_at_release_m": behind,
                    "surface_distance_m_max": _max(self.hand_surface_distance_m(arm.hand_m[s:e])),
                })
        return rows

    def reach_figures(self) -> dict[str, float]:
        n_contact = n_beyond = 0
        ratios, surf = [], []
        for limb in HANDS:
            on = self.contacts[limb]
            arm = self.arms[limb[0]]
            if not np.any(on):
                continue
            surf.append(_max(self.hand_surface_distance_m(arm.hand_m[on])))
            if arm.shoulder_m is None or not np.isfinite(arm.length_m):
                continue
            d = np.linalg.norm(arm.shoulder_m[on] - arm.hand_m[on], axis=1)
            n_contact += int(d.size)
            n_beyond += int(np.sum(d > arm.length_m + REACH_TOLERANCE_M))
            ratios.append(float(np.max(d)) / arm.length_m)
        return {
            "arm_length_L_m": self.arms["L"].length_m, "arm_length_R_m": self.arms["R"].length_m,
            "hand_contact_frames": n_contact, "reach_beyond_frames": n_beyond,
            "reach_beyond_frac": n_beyond / n_contact if n_contact else math.nan,
            "reach_max_ratio": _max(ratios), "hand_surface_dist_max_m": _max(surf),
        }

    # ---- beam -------------------------------------------------------------------------------
    def _on_beam(self, p: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Points (T, 3) whose horizontal position lies on some beam's top face."""
        inside = np.zeros(p.shape[0], dtype=bool)
        for s in self.beams:
            c = np.asarray(s.center_m)
            hx, hy = s.half_extent_m
            inside |= (np.abs(p[:, 0] - c[0]) <= hx) & (np.abs(p[:, 1] - c[1]) <= hy)
        return inside

    def beam_figures(self) -> dict[str, float]:
        if not self.beams:
            return {"beam_off_frames": math.nan, "beam_feet_gap_min_m": math.nan}
        pts = self.motion.points_world_m
        on = {f: self._on_beam(pts[f]) for f in FEET}
        off = sum(int(np.sum(self.contacts[f] & ~on[f])) for f in FEET)
        ds = self.contacts["LF"] & self.contacts["RF"] & on["LF"] & on["RF"]
        gap = np.linalg.norm(pts["LF"][ds, :2] - pts["RF"][ds, :2], axis=1)
        return {"beam_off_frames": off, "beam_feet_gap_min_m": float(np.min(gap)) if gap.size else math.nan}


def bone_variation(skeleton) -> pd.DataFrame:
    """Per bone (joint -> parent) of any Skeleton: ``bone`` ('parent->joint'), ``median_m``,
    ``range_m`` (max - min over frames) and ``var_frac`` (range / median; NaN for bones with a
    median under :data:`MIN_BONE_LENGTH_M`)."""
    import pandas as pd

    p = skeleton.p_world_m
    pairs = [(j, par) for j, par in enumerate(skeleton.parents) if par >= 0]
    if not pairs:
        return pd.DataFrame(columns=["bone", "median_m", "range_m", "var_frac"])
    j_idx = np.array([j for j, _ in pairs])
    p_idx = np.array([par for _, par in pairs])
    length = np.linalg.norm(p[:, j_idx] - p[:, p_idx], axis=2)  # (T, B)
    med = np.median(length, axis=0)
    rng = np.ptp(length, axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        frac = np.where(med >= MIN_BONE_LENGTH_M, rng / med, np.nan)
    return pd.DataFrame({"bone": [f"{skeleton.names[par]}->{skeleton.names[j]}" for j, par in pairs],
                         "median_m": med, "range_m": rng, "var_frac": frac})


def _bone_figures(motion: Motion) -> dict[str, Any]:
    if motion.skeleton is None:
        return {"bone_var_frac_max": math.nan, "bone_var_m_max": math.nan, "bone_var_worst": None, "bone_var_n_over": math.nan}
    bv = bone_variation(motion.skeleton)
    if bv.empty:
        return {"bone_var_frac_max": math.nan, "bone_var_m_max": math.nan, "bone_var_worst": None, "bone_var_n_over": 0}
    frac = bv["var_frac"].to_numpy(dtype=float)
    worst = None if np.all(np.isnan(frac)) else str(bv["bone"].iloc[int(np.nanargmax(frac))])
    over = (np.nan_to_num(frac, nan=0.0) > ACCEPTANCE_BOUNDS["bone_var_frac"][1]) & \
        (bv["range_m"].to_numpy() > ACCEPTANCE_BOUNDS["bone_var_m"][1])
    return {"bone_var_frac_max": _max(frac), "bone_var_m_max": _max(bv["range_m"]), "bone_var_worst": worst,
            "bone_var_n_over": int(np.sum(over))}


# --------------------------------------------------------------------------------------------
# Public API
# --------------------------------------------------------------------------------------------


def measure_gait(motion: Motion, contacts: Mapping[str, Any] | None = None, *, motion_id: str | None = None) -> dict[str, Any]:
    """One row of gait figures of ``motion`` (keys :data:`PER_MOTION_COLUMNS`); see the module
    docstring for landings, the walking part, direction, steps and the CoM filter.

    Identity: ``motion_id`` (default ``meta['source']``), ``task``, ``direction``,
    ``subject_height_m`` from ``motion.meta`` (None/NaN where absent), ``beam`` (a surface of kind
    beam exists), ``contacts_from`` ('argument' or 'contacts_truth').
    Steps: ``step_length_m`` median over successive landings of opposite feet of the forward
    distance from the first landing's sole point (at its landing frame) to the second's;
    ``step_time_s`` the median time between them; ``n_steps`` landings in the walking part
    ``(a, b]``; ``cadence_steps_per_min`` = 60 n_steps / (t_b - t_a); ``walk_distance_m`` the CoM's
    forward displacement from a to b and ``speed_m_s`` it over t_b - t_a; ``stance_frac`` median
    over cycles (landing to next landing of the same foot) of the share of the cycle's frames the
    foot is in contact; ``double_support_frac`` share of frames [a, b) with both feet in contact;
    ``step_width_m`` median lateral distance between the sole points of successive stance runs of
    opposite feet at their mid-stance frames (runs touching the first or last frame, the standing
    start and end, are left out) and ``step_width_sd_m`` their sample SD (ddof 1).
    CoM (filtered): ``com_bob_m`` median over steps of max - min height; ``com_sway_m`` median over
    strides of max - min lateral position; ``com_speed_swing`` median over steps of
    (max - min) / mean of the forward CoM speed; ``com_speed_swing_floor`` the same on floor
    trials, NaN on beam trials.
    Hands: holds are hand-contact runs of at least :data:`MIN_HOLD_S` (see :func:`holds`);
    ``hold_n``, ``hold_s_median``, ``hold_travel_m_median``, ``hold_travel_m_max``.
    Reach: ``arm_length_{L,R}_m`` = sum of the median lengths shoulder->elbow, elbow->wrist,
    wrist->hand (:data:`ARM_JOINTS`; the hand is the skeleton's hand joint, else the Motion's
    ``LH``/``RH`` point; NaN where shoulder, elbow or wrist is absent); over hand-contact frames
    (every frame of LH/RH contact, holds or not) with a known arm: ``hand_contact_frames``,
    ``reach_beyond_frames`` (shoulder to hand point distance > arm length +
    :data:`REACH_TOLERANCE_M`), ``reach_beyond_frac`` their ratio, ``reach_max_ratio`` the largest
    distance / arm length.
    ``hand_surface_dist_max_m``: max over hand-contact frames of the hand point's distance to the
    nearest handrail/table surface, ``min_s |Surface.distance_m|`` (for a box: height above the
    top, plus the horizontal distance outside it).
    Beam (NaN without a beam box): ``beam_off_frames`` foot-contact frames (counted per foot)
    whose sole point lies horizontally outside every beam's top face (frames on the floor before
    or after a beam count too); ``beam_feet_gap_min_m`` min over frames with both feet in contact
    and both sole points over the beam of their horizontal distance.
    Bones (:func:`bone_variation`): ``bone_var_frac_max`` max over bones of (max - min) / median
    length, ``bone_var_m_max`` max over bones of max - min (m), ``bone_var_worst`` the bone of the
    largest fraction, ``bone_var_n_over`` bones over both acceptance tolerances (2 % and 3 mm).
    """
    g = _Gait(motion, contacts, motion_id)
    meta = motion.meta
    height = meta.get("subject_height_m")
    row: dict[str, Any] = {
        "motion_id": g.motion_id, "task": meta.get("task"), "direction": meta.get("direction"),
        "subject_height_m": float(height) if height is not None else math.nan,
        "beam": any(s.kind == "beam" for s in motion.surfaces), "contacts_from": g.contacts_from,
        "n_frames": motion.n_frames, "frame_rate_hz": motion.frame_rate_hz,
        "duration_s": float(motion.times_s[-1] - motion.times_s[0]),
    }
    row.update(g.step_figures())
    row.update(g.com_figures())
    hold_list = g.hold_rows()
    row.update(
        hold_n=len(hold_list), hold_s_median=_median([h["hold_s"] for h in hold_list]),
        hold_travel_m_median=_median([h["travel_m"] for h in hold_list]),
        hold_travel_m_max=_max([h["travel_m"] for h in hold_list]),
    )
    row.update(g.reach_figures())
    row.update(g.beam_figures())
    row.update(_bone_figures(motion))
    return {k: row[k] for k in PER_MOTION_COLUMNS}


def holds(motion: Motion, contacts: Mapping[str, Any] | None = None, *, motion_id: str | None = None) -> pd.DataFrame:
    """One row per hold (hand-contact run of ``LH``/``RH`` lasting at least :data:`MIN_HOLD_S`),
    columns :data:`HOLD_COLUMNS`.

    ``t0_s`` the time of the first contact frame, ``t1_s`` the end of the last one (the next
    frame's time), ``hold_s = t1_s - t0_s``; ``travel_m`` the horizontal distance between the CoM
    at the first and at the last frame; ``reach_grasp``/``reach_release`` the shoulder to hand
    point distance at the first/last frame divided by the arm length (see :func:`measure_gait`);
    ``behind_at_release_m`` (shoulder - hand) . forward at the last frame (positive: the hand is
    behind the shoulder); ``surface_distance_m_max`` max over the hold of the hand point's
    distance to the nearest handrail/table surface.
    """
    import pandas as pd

    rows = _Gait(motion, contacts, motion_id).hold_rows()
    return pd.DataFrame(rows, columns=list(HOLD_COLUMNS))


def gait_table(rows: Iterable[Mapping[str, Any]]) -> pd.DataFrame:
    """The per-motion rows of :func:`measure_gait` as a DataFrame, columns in :data:`PER_MOTION_COLUMNS` order."""
    import pandas as pd

    df = pd.DataFrame(list(rows))
    missing = [c for c in PER_MOTION_COLUMNS if c not in df.columns]
    if df.empty:
        return pd.DataFrame(columns=list(PER_MOTION_COLUMNS))
    if missing:
        raise InvalidRecordError(f"gait_table: rows lack {missing}; build them with measure_gait(motion, contacts)")
    extra = [c for c in df.columns if c not in PER_MOTION_COLUMNS]
    return df[list(PER_MOTION_COLUMNS) + extra]


def contact_intervals(motion: Motion, contacts: Mapping[str, Any] | None = None) -> dict[str, list[tuple[float, float]]]:
    """Per limb, the contact runs as (start, end) times relative to the motion's first frame
    (start: the first contact frame's time; end: the time of the frame after the last one)."""
    cts, _ = _resolve_contacts(motion, contacts)
    t = motion.times_s - motion.times_s[0]
    t_end = np.append(t[1:], t[-1] + float(np.median(np.diff(t))))
    out = {}
    for limb in FEET + HANDS:
        s, e = true_runs(cts[limb])
        out[limb] = [(float(t[a]), float(t_end[b - 1])) for a, b in zip(s, e)]
    return out


_MIRROR = {"LF": "RF", "RF": "LF", "LH": "RH", "RH": "LH"}


def _events(intervals: Mapping[str, Sequence[tuple[float, float]]], limb: str) -> NDArray[np.float64]:
    return np.asarray(list(intervals.get(limb, ())), dtype=np.float64).reshape(-1, 2)


def _same_timing(a: Mapping, b: Mapping, tol_s: float, mapping: Mapping[str, str]) -> bool:
    for limb in FEET + HANDS:
        ea, eb = _events(a, limb), _events(b, mapping[limb])
        if ea.shape != eb.shape or (ea.size and np.max(np.abs(ea - eb)) > tol_s + 1e-9):
            return False
    return True


def timing_twins(rows: Iterable[tuple[str, str, str, Mapping[str, Sequence[tuple[float, float]]]]], *,
                 tol_s: float = 0.01) -> list[dict[str, Any]]:
    """Pairs of motions whose contact timing is a copy: same task, different direction, the same
    number of contact intervals per limb and every interval start and end (seconds from the
    motion's first frame, as :func:`contact_intervals` gives them) within ``tol_s`` (one frame at
    100 Hz by default). Limbs are compared as they are and mirrored (LF<->RF, LH<->RH), since a
    walk in the other direction with the support on the same side uses the other hand.

    rows: ``(motion_id, task, direction, intervals)`` with intervals limb -> [(t0_s, t1_s), ...].
    Returns one dict per pair: ``motion_a``, ``motion_b``, ``task``, ``mirrored`` (True where it
    matched only with the limbs swapped). Motions without any contact interval are never twins.
    """
    by_task: dict[str, list[tuple[str, str, Mapping]]] = {}
    for motion_id, task, direction, intervals in rows:
        if sum(len(v) for v in intervals.values()) == 0:
            continue
        by_task.setdefault(task, []).append((motion_id, direction, intervals))
    ident = {limb: limb for limb in FEET + HANDS}
    out = []
    for task, items in by_task.items():
        for i in range(len(items)):
            for j in range(i + 1, len(items)):
                (ida, da, ia), (idb, db, ib) = items[i], items[j]
                if da is None or db is None or da == db:
                    continue
                if _same_timing(ia, ib, tol_s, ident):
                    out.append({"motion_a": ida, "motion_b": idb, "task": task, "mirrored": False})
                elif _same_timing(ia, ib, tol_s, _MIRROR):
                    out.append({"motion_a": ida, "motion_b": idb, "task": task, "mirrored": True})
    return out


# --------------------------------------------------------------------------------------------
# Acceptance and the report
# --------------------------------------------------------------------------------------------


def _within(v: float, bounds: tuple[float | None, float | None]) -> bool:
    lo, hi = bounds
    return bool(np.isfinite(v) and (lo is None or v >= lo - 1e-12) and (hi is None or v <= hi + 1e-12))


def _bound_text(bounds: tuple[float | None, float | None], unit: str = "", scale: float = 1.0) -> str:
    lo, hi = bounds
    f = lambda x: f"{x * scale:g}"  # noqa: E731
    if lo is not None and hi is not None:
        return f"{f(lo)}–{f(hi)}{unit}"
    return f"≥ {f(lo)}{unit}" if lo is not None else f"≤ {f(hi)}{unit}"


def _col(df: pd.DataFrame, name: str) -> NDArray[np.float64]:
    import pandas as pd

    if df is None or df.empty or name not in df.columns:
        return np.array([], dtype=float)
    v = pd.to_numeric(df[name], errors="coerce").to_numpy(dtype=float)
    return v[np.isfinite(v)]


def acceptance(per_motion_df: pd.DataFrame, holds_df: pd.DataFrame | None,
               twins: Sequence[Mapping[str, Any]] | None) -> list[dict[str, Any]]:
    """The corpus-level acceptance checks of :data:`ACCEPTANCE_BOUNDS`, one dict per check:
    ``name``, ``value`` (float, NaN without data), ``bound`` (text), ``ok`` (True/False, None where
    there is nothing to check), ``detail`` (text).

    - hand-contact frames beyond arm's length: sum of ``reach_beyond_frames`` / sum of
      ``hand_contact_frames`` over the corpus;
    - bone-length variation: value the max ``bone_var_frac_max``; ok when no bone of any motion
      exceeds both 2 % and 3 mm (``bone_var_n_over`` all 0);
    - body travel per hold: median and 95th percentile of ``travel_m`` over all holds;
    - CoM forward-speed swing per floor step: the largest per-motion ``com_speed_swing_floor``;
    - step-width SD within a plain-walk trial: the smallest ``step_width_sd_m`` of task
      :data:`PLAIN_WALK_TASK`;
    - timing twins: the number of pairs from :func:`timing_twins` (None: not checked);
    - hand distance to the supporting surface while holding: the largest ``hand_surface_dist_max_m``;
    - beam: the sum of ``beam_off_frames`` and the smallest ``beam_feet_gap_min_m`` over beam trials;
    - plain walking step length, cadence, double support, CoM bob: value the median over the
      plain-walk trials, ok when every trial lies within the bounds.
    """
    import pandas as pd

    B = ACCEPTANCE_BOUNDS
    df = per_motion_df if per_motion_df is not None else pd.DataFrame()
    out: list[dict[str, Any]] = []

    def add(name, value, bounds, *, unit="", scale=1.0, ok=None, detail="", has_data=True):
        value = float(value) if value is not None else math.nan
        if ok is None and has_data:
            ok = _within(value, bounds)
        out.append({"name": name, "value": value, "bound": _bound_text(bounds, unit, scale),
                    "ok": (bool(ok) if has_data else None), "detail": detail})

    n_contact = _col(df, "hand_contact_frames").sum()
    n_beyond = _col(df, "reach_beyond_frames").sum()
    add("hand-contact frames beyond arm's length (share)", n_beyond / n_contact if n_contact else math.nan,
        B["reach_beyond_frac"], unit=" %", scale=100.0, has_data=bool(n_contact),
        detail=f"{int(n_beyond)} of {int(n_contact)} frames; max reach ratio {_max(_col(df, 'reach_max_ratio')):.3f}")
    frac, rng, n_over = _col(df, "bone_var_frac_max"), _col(df, "bone_var_m_max"), _col(df, "bone_var_n_over")
    add("bone-length variation, worst bone (max-min)/median", _max(frac), (None, B["bone_var_frac"][1]), unit=" %",
        scale=100.0, ok=bool(n_over.sum() == 0), has_data=bool(frac.size),
        detail=f"per bone ≤ {B['bone_var_frac'][1] * 100:g} % or ≤ {B['bone_var_m'][1] * 1000:g} mm; "
               f"max range {_max(rng) * 1000:.1f} mm; {int(n_over.sum())} bones over both in "
               f"{int(np.sum(n_over > 0))} motions")
    travel = _col(holds_df, "travel_m")
    add("body travel per hold, median", _median(travel), B["hold_travel_median_m"], unit=" m",
        has_data=bool(travel.size), detail=f"{travel.size} holds")
    add("body travel per hold, 95th percentile", float(np.percentile(travel, 95)) if travel.size else math.nan,
        B["hold_travel_p95_m"], unit=" m", has_data=bool(travel.size), detail=f"max {_max(travel):.2f} m")
    swing = _col(df, "com_speed_swing_floor")
    add("CoM forward-speed swing per floor step (worst motion's median)", _max(swing), B["com_speed_swing_floor"],
        has_data=bool(swing.size), detail=f"median over motions {_median(swing):.3f}, {swing.size} floor motions")
    walk = df[df["task"] == PLAIN_WALK_TASK] if "task" in df.columns else df.iloc[0:0]
    sd = _col(walk, "step_width_sd_m")
    add("step-width SD within a plain-walk trial (smallest)", float(np.min(sd)) if sd.size else math.nan,
        B["walk_step_width_sd_m"], unit=" m", has_data=bool(sd.size), detail=f"{sd.size} plain walks")
    if twins is None:
        add("timing twins (same task, opposite direction, same contact timing)", math.nan, B["timing_twins"],
            has_data=False, detail="not checked (no twins given)")
    else:
        pairs = list(twins)
        add("timing twins (same task, opposite direction, same contact timing)", len(pairs), B["timing_twins"],
            detail=", ".join(f"{p['motion_a']}~{p['motion_b']}" for p in pairs[:4]) + (" ..." if len(pairs) > 4 else ""))
    hand = _col(df, "hand_surface_dist_max_m")
    add("hand distance to the supporting surface while holding (max)", _max(hand), B["hand_surface_dist_m"],
        unit=" m", has_data=bool(hand.size), detail=f"median over motions {_median(hand):.3f} m")
    beam_df = df[df["beam"].astype(bool)] if "beam" in df.columns else df.iloc[0:0]
    off = _col(beam_df, "beam_off_frames")
    add("beam: foot-contact frames off the beam", off.sum() if off.size else math.nan, B["beam_off_frames"],
        has_data=bool(off.size), detail=f"{int(np.sum(off > 0))} of {off.size} beam trials")
    gap = _col(beam_df, "beam_feet_gap_min_m")
    add("beam: feet apart in double support on the beam (smallest)", float(np.min(gap)) if gap.size else math.nan,
        B["beam_feet_gap_min_m"], unit=" m", has_data=bool(gap.size), detail=f"{gap.size} beam trials")
    for col, key, label, unit in (
        ("step_length_m", "walk_step_length_m", "plain walking: step length", " m"),
        ("cadence_steps_per_min", "walk_cadence_steps_per_min", "plain walking: cadence", " /min"),
        ("double_support_frac", "walk_double_support_frac", "plain walking: double support", ""),
        ("com_bob_m", "walk_com_bob_m", "plain walking: CoM bob", " m"),
    ):
        v = _col(walk, col)
        inside = np.array([_within(x, B[key]) for x in v], dtype=bool)
        add(f"{label} (median of trials; all trials within)", _median(v), B[key], unit=unit, has_data=bool(v.size),
            ok=bool(inside.all()) if v.size else None,
            detail=(f"range {v.min():.3g}–{v.max():.3g}, {int(np.sum(~inside))} of {v.size} outside" if v.size else ""))
    return out


#: Rows of the per-task tables: (column, label).
REPORT_FIGURES: tuple[tuple[str, str], ...] = (
    ("speed_m_s", "speed (m/s)"), ("step_length_m", "step length (m)"), ("step_time_s", "step time (s)"),
    ("cadence_steps_per_min", "cadence (steps/min)"), ("stance_frac", "stance (share of cycle)"),
    ("double_support_frac", "double support (share)"), ("step_width_m", "step width (m)"),
    ("step_width_sd_m", "step width SD (m)"), ("com_bob_m", "CoM bob (m)"), ("com_sway_m", "CoM sway (m)"),
    ("com_speed_swing", "CoM speed swing"), ("com_speed_swing_floor", "CoM speed swing, floor"),
    ("hold_n", "holds per motion"), ("hold_s_median", "hold duration, median (s)"),
    ("hold_travel_m_median", "travel per hold, median (m)"), ("hold_travel_m_max", "travel per hold, max (m)"),
    ("reach_beyond_frac", "hand frames beyond reach (share)"), ("reach_max_ratio", "reach, max / arm length"),
    ("hand_surface_dist_max_m", "hand-surface distance, max (m)"), ("beam_off_frames", "foot frames off the beam"),
    ("beam_feet_gap_min_m", "feet gap on the beam, min (m)"), ("bone_var_frac_max", "bone variation, worst (share)"),
    ("bone_var_m_max", "bone variation, worst (m)"),
)
#: Per-hold rows of the per-task tables (from the holds table).
REPORT_HOLD_FIGURES: tuple[tuple[str, str], ...] = (
    ("hold_s", "per hold: duration (s)"), ("travel_m", "per hold: body travel (m)"),
    ("reach_grasp", "per hold: reach at grasp / arm"), ("reach_release", "per hold: reach at release / arm"),
    ("behind_at_release_m", "per hold: hand behind shoulder at release (m)"),
)


def _fmt_value(col: str, v: float) -> str:
    if v is None or not np.isfinite(v):
        return "—"
    if col.endswith("_frames") or col in ("hold_n", "n_steps"):
        return f"{v:.0f}"
    if col.startswith("cadence"):
        return f"{v:.1f}"
    return f"{v:.3f}" if abs(v) < 100 else f"{v:.0f}"


def _task_conditions(task: str) -> list[str]:
    if task == PLAIN_WALK_TASK:
        return ["level"]
    if "beam" in str(task):
        return ["beam", "supported"]
    return ["supported", "level"]


def literature_for(figure: str, task: str) -> str:
    """The literature range of ``figure`` that applies to ``task`` with its condition, or '—'."""
    for cond in _task_conditions(task):
        for r in LITERATURE:
            if r.figure == figure and r.condition == cond:
                return f"{r.text()} ({cond})"
    return "—"


def _median_range(col: str, v: NDArray[np.float64]) -> tuple[str, str]:
    if not v.size:
        return "—", "—"
    return _fmt_value(col, float(np.median(v))), f"{_fmt_value(col, float(v.min()))}–{_fmt_value(col, float(v.max()))}"


def gait_by_task_markdown(per_motion_df: pd.DataFrame, holds_df: pd.DataFrame | None,
                          reference_df: pd.DataFrame | None = None, *,
                          twins: Sequence[Mapping[str, Any]] | None = None) -> str:
    """Markdown: one table per task (median and min–max per figure over its motions; per-hold rows
    over its holds, joined on ``motion_id``; the literature range that applies to the task,
    :func:`literature_for`; one column per row of ``reference_df``, real walks measured the same
    way), then the corpus-level acceptance (:func:`acceptance`) with measured value and pass/fail.
    Figures NaN for every motion of a task and every reference are left out of its table."""
    import pandas as pd

    df = per_motion_df.copy()
    if "task" in df.columns:
        df["task"] = df["task"].where(df["task"].notna(), "?")
    ref = reference_df if reference_df is not None else pd.DataFrame()
    ref_names = [str(x) for x in ref["motion_id"]] if not ref.empty else []
    hd = holds_df if holds_df is not None else pd.DataFrame(columns=list(HOLD_COLUMNS))
    lines = ["# Gait figures by task", "",
             "Median and range over the task's motions; literature ranges from gait-facts.md "
             "(condition in brackets); reference columns are real walks measured the same way.", ""]
    tasks = list(dict.fromkeys(df["task"].tolist())) if not df.empty else []
    for task in tasks:
        sub = df[df["task"] == task]
        hsub = hd[hd["motion_id"].isin(sub["motion_id"])] if not hd.empty else hd
        lines += [f"## {task} ({len(sub)} motions, {len(hsub)} holds)", ""]
        head = ["figure", "median", "range", "literature"] + ref_names
        lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for col, label in REPORT_FIGURES:
            v = _col(sub, col)
            refs = [_fmt_value(col, float(x)) if np.isfinite(float(x)) else "—"
                    for x in pd.to_numeric(ref[col], errors="coerce")] if ref_names and col in ref else ["—"] * len(ref_names)
            if not v.size and all(r == "—" for r in refs):
                continue
            med, rng = _median_range(col, v)
            lines.append("| " + " | ".join([label, med, rng, literature_for(col, task)] + refs) + " |")
        for col, label in REPORT_HOLD_FIGURES:
            v = _col(hsub, col)
            if v.size:
                med, rng = _median_range(col, v)
                lit = literature_for("hold_travel_m_median", task) if col == "travel_m" else "—"
                lines.append("| " + " | ".join([label, med, rng, lit] + ["—"] * len(ref_names)) + " |")
        lines.append("")
    lines += ["## Acceptance (whole corpus)", "", "| check | value | bound | result | detail |", "|---|---|---|---|---|"]
    for a in acceptance(df, hd, twins):
        scale = 100.0 if "%" in a["bound"] else 1.0
        val = "—" if not np.isfinite(a["value"]) else (f"{a['value'] * scale:.2f} %" if scale != 1.0 else f"{a['value']:.4g}")
        res = "n/a" if a["ok"] is None else ("pass" if a["ok"] else "**FAIL**")
        lines.append(f"| {a['name']} | {val} | {a['bound']} | {res} | {a['detail']} |")
    return "\n".join(lines) + "\n"


__all__ = [
    "ACCEPTANCE_BOUNDS", "ARM_JOINTS", "HOLD_COLUMNS", "LITERATURE", "LitRange", "PER_MOTION_COLUMNS",
    "acceptance", "bone_variation", "contact_intervals", "gait_by_task_markdown", "gait_table", "holds",
    "literature_for", "lowpass_zero_phase", "measure_gait", "timing_twins",
]
