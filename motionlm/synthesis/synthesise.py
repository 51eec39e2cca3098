"""Plan -> whole-body motion: :func:`synthesise_plan`.

A :class:`~motionlm.planning.Plan` (shape-pose tokens and their CoM positions along the walk)
becomes a :class:`~motionlm.motion.record.Motion` of the synthetic generator's skeleton, exactly
like the readers and :func:`motionlm.motion.synthetic.generate_motions` produce (points LF, RF,
LH, RH, pelvis; com; R_world_body; surfaces with the floor and the task's supports; skeleton;
contacts_truth; meta). The walker faces +x along y = 0 from ``start_position_m``; the body frame
is the world frame (no turning).

1. **Timing** (:func:`motionlm.synthesis.layout.timeline`): pose i lasts the corpus's mean
   duration of its support pose (:func:`motionlm.synthesis.closed_loop.support_durations_s`);
   the first and last pose last at least ``stand_s`` (standing still).
2. **Placement** (:func:`motionlm.synthesis.layout.place_for_readback`): at the middle of pose i
   the pelvis is placed so that the pose's CoM (its catalogue skeleton's) is at the planned
   position, and every limb at the representative's offset from the pelvis (body frame), up to
   the least-squares compromise between the poses of one hold: a limb in contact stays at one
   world point for its whole hold (the floor, or the rail or table of its hand window).
3. **Paths**: the pelvis and the trunk lean (the representative's skeleton's neck over its
   pelvis) follow a monotone cubic (:func:`~motionlm.synthesis.layout.pchip`) through the poses'
   middle times, at rest at both ends. Every limb follows the same kind of cubic through its hold
   points (at each hold's start and end) and, in every pose where it is free, pelvis + the
   representative's offset at the pose's middle (the swing foot and the moving hand are where
   the representative has them), plus the generator's minimum-jerk lift arc (``lift_bump``:
   ``swing_lift_m`` for a foot, ``hand_lift_m`` for a hand) on each move off and onto a hold, so
   it clears the floor, the rail or the table's edge.
4. **Body**: the generator's IK (:func:`~motionlm.motion.synthetic.body.solve_body`: fixed segment
   lengths, knees off the singularity through its pre-swing profile, feet pitching where the leg
   needs it, a target beyond reach pulled in and counted in ``meta["ik_clamped_frames"]``); the
   pelvis lowered where a hip would not reach its stance foot
   (:func:`~motionlm.motion.synthetic.locomotion.leg_reach_cap`, opened and smoothed as the
   generator does), so a standing foot never slides; a hand hold moved along the walk into the
   range its shoulder reaches for the whole hold, and the trunk leaned after a hand it still
   does not reach (``meta["held_beyond_reach_frames"]`` counts what even that leaves).
5. **Detector timing**: two passes; the second moves each limb's lift-offs and landings by the
   lag the contact detector showed on the first (:func:`_event_shifts`), so the detected support
   intervals match the planned ones.

Continuing a walk: ``start_time_s`` and ``start_position_m`` place the plan's first pose at a
time and a position along the walk, so a plan computed from the state at the end of an executed
prefix (the receding-horizon demo) is synthesised where the prefix stopped; concatenate the
prefix's frames before ``start_time_s`` with the continuation's frames (the continuation starts
from its own first representative; it does not blend from the prefix's last frame).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from motionlm.errors import ConfigError
from motionlm.motion.record import LIMBS, Motion, Skeleton, Surface, floor
from motionlm.motion.synthetic.body import (
    SKELETON_NAMES,
    SKELETON_PARENTS,
    BodyModel,
    UpperBody,
    com_of,
    heading_axes,
    solve_body,
    upper_body,
)
from motionlm.motion.synthetic.config import BodyParams, GeometryParams, HandParams, PostureParams
from motionlm.motion.synthetic.hands import lift_bump
from motionlm.motion.synthetic.locomotion import leg_reach_cap, opened_smooth, preswing_profile
from motionlm.motion.synthetic.scene import handrail_surface, table_surface
from motionlm.planning.plan import Plan
from motionlm.planning.slip import skeletons_com_x_m
from motionlm.planning.task import Task
from motionlm.planning.translation import TranslationModel
from motionlm.segmentation.contacts import ContactConfig, detect_contacts
from motionlm.synthesis.layout import Placement, Timeline, pchip, place_for_readback, timeline

#: Mean interval duration (s) per support pose of the default synthetic corpus (seed 0), the
#: first and last interval of each motion (standing) left out:
#: ``support_durations_s(default_corpus(0)[0])`` rounded to 10 ms; used when no corpus is given.
DEFAULT_DURATIONS_S: dict[str, float] = {
    "LF": 0.42, "RF": 0.41, "LFRF": 0.20, "LFLH": 0.25, "LFRH": 0.29, "RFLH": 0.30, "RFRH": 0.30,
    "LFRFLH": 0.20, "LFRFRH": 0.19, "LFLHRH": 0.28, "RFLHRH": 0.25, "LFRFLHRH": 0.30,
}

_HAND_KINDS = ("handrail", "table")

#: the most a limb's lift-off or landing is moved to meet the detector's timing (seconds)
MAX_EVENT_SHIFT_S = 0.08

#: a held hand stays this much within the arm's full reach (shoulder to hand centre)
REACH_MARGIN_M = 0.01


@dataclass(frozen=True, kw_only=True)
class SynthesisSettings:
    """How a plan becomes a motion (module docstring).

    stand_s: the first and the last pose last at least this long (standing still).
    swing_lift_m: the arc a swing foot adds above its path through the representatives (so it
        clears the floor even where a representative's swing foot is low).
    hand_lift_m: the arc a hand adds when it moves onto or off a support.
    support_kinds: the support each hand's windows stand for: ``handrail`` or ``table``.
    support_margin_m: a built rail or table reaches this far beyond its outermost grasp and the
        window it stands for.
    trunk_lean_rad: the forward trunk lean where the catalogue has no skeletons.
    position_weight: inf (the default) puts every pose's CoM at its planned position; a finite
        weight lets the placement trade the planned positions against the holds' consistency
        (:func:`~motionlm.synthesis.layout.place_poses`).
    """

    stand_s: float = 0.6
    swing_lift_m: float = 0.03
    hand_lift_m: float = HandParams.lift_m
    support_kinds: Mapping[str, str] = field(default_factory=lambda: {"LH": "handrail", "RH": "handrail"})
    support_margin_m: float = 0.3
    trunk_lean_rad: float = 0.05
    position_weight: float = math.inf

    def __post_init__(self) -> None:
        for name in ("stand_s", "swing_lift_m", "hand_lift_m", "support_margin_m"):
            v = getattr(self, name)
            if not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
                raise ConfigError(f"synthesis.{name} must be a finite number >= 0, got {v!r}")
        if not self.position_weight > 0:
            raise ConfigError(f"synthesis.position_weight must be > 0 (inf: the planned positions exactly), "
                              f"got {self.position_weight!r}")
        bad = {k: v for k, v in self.support_kinds.items() if k not in ("LH", "RH") or v not in _HAND_KINDS}
        if bad:
            raise ConfigError(f"synthesis.support_kinds: expected LH/RH -> one of {_HAND_KINDS}, got {bad}")


@dataclass(frozen=True, slots=True)
class _SupportLine:
    """A hand window of the task as one rail or table: its hand, its span along the walk (world x)."""

    limb: str
    x0_m: float
    x1_m: float

    @property
    def side(self) -> int:
        return 1 if self.limb == "LH" else -1


def _representative_offsets(tokens: Sequence[str], representatives: Mapping[str, object], scale: float) -> NDArray:
    missing = [t for t in dict.fromkeys(tokens) if t not in representatives]
    if missing:
        raise ConfigError(f"synthesise_plan: the representatives have no entry for {missing}; pass the catalogue "
                          "the plan's model was trained with (catalogue.representatives_)")
    out = []
    for t in tokens:
        v = np.asarray(representatives[t], dtype=np.float64).reshape(-1)
        if v.shape != (12,) or not np.all(np.isfinite(v)):
            raise ConfigError(f"synthesise_plan: representative of {t} must be 12 finite numbers, got {v.shape}")
        out.append(v.reshape(4, 3) * scale)
    return np.stack(out)


def _trunk_lean(tokens: Sequence[str], skeletons: Mapping[str, object] | None, default_rad: float) -> NDArray:
    """(n, 2) forward and sideways trunk lean of each pose: its skeleton's neck over the pelvis."""
    out = np.tile([default_rad, 0.0], (len(tokens), 1))
    for i, t in enumerate(tokens):
        sk = (skeletons or {}).get(t)
        if sk is None:
            continue
        names, _, p_body = sk
        if "neck" in names and "pelvis" in names:
            d = np.asarray(p_body[list(names).index("neck")]) - np.asarray(p_body[list(names).index("pelvis")])
            if d[2] > 0:
                out[i] = (math.atan2(d[0], d[2]), math.atan2(d[1], d[2]))
    return out


def _com_offsets(tokens: Sequence[str], skeletons: Mapping[str, object] | None, scale: float) -> NDArray:
    """(n,) the forward offset of the CoM from the pelvis in each pose's skeleton (body frame; 0
    where the catalogue has no skeleton of the generator's joints): the geometry the planner's slip
    constraint uses too (:func:`motionlm.planning.slip.skeletons_com_x_m`)."""
    return skeletons_com_x_m([(skeletons or {}).get(t) for t in tokens]) * scale


def _hand_lines(line: Timeline, task: Task, positions_m: Sequence[float], start_position_m: float) -> tuple[
        list[_SupportLine], list[int]]:
    """Every hand window of the task as a support line, and the line of each hold (-1: a foot)."""
    lines: list[_SupportLine] = []
    index: dict[tuple[str, int], int] = {}
    for limb in ("LH", "RH"):
        for w_i, w in enumerate(task.limb_windows(limb)):
            index[(limb, w_i)] = len(lines)
            lines.append(_SupportLine(limb, start_position_m + w.start_m, start_position_m + w.end_m))
    hold_line = []
    for h in line.holds():
        if h.limb not in ("LH", "RH"):
            hold_line.append(-1)
            continue
        mean_pos = float(np.mean(np.asarray(positions_m)[h.first:h.last + 1]))
        wins = task.limb_windows(h.limb)
        if not wins:
            raise ConfigError(f"synthesise_plan: the plan holds {h.limb} at poses {h.first}..{h.last} but the task "
                              f"{task.name or '(unnamed)'} has no {h.limb} window; synthesise a plan of this task")
        w_i = int(np.argmin([0.0 if w.covers(mean_pos) else min(abs(mean_pos - w.start_m), abs(mean_pos - w.end_m))
                             for w in wins]))
        hold_line.append(index[(h.limb, w_i)])
    return lines, hold_line


def _scene_grip(surface: Surface, hands: HandParams) -> tuple[float, float]:
    """(y, z) of a hand centre holding ``surface`` (a rail's top, a table's near part)."""
    if surface.kind == "handrail":
        return float(surface.p0_m[1]), float(surface.p0_m[2]) + surface.radius_m + hands.contact_offset_m
    cy, hy = surface.center_m[1], surface.half_extent_m[1]
    near = cy - hy if cy > 0 else cy + hy
    return float(near + math.copysign(hands.table_inset_m, cy)), float(surface.center_m[2]) + hands.contact_offset_m


def _fixed_from_scene(scene: Sequence[Surface], lines: Sequence[_SupportLine], hands: HandParams) -> dict[int, tuple[float, float]]:
    fixed = {}
    for r, ln in enumerate(lines):
        cands = []
        for s in scene:
            if s.kind not in _HAND_KINDS:
                continue
            if s.kind == "handrail":
                xs, y = sorted((s.p0_m[0], s.p1_m[0])), s.p0_m[1]
            else:
                xs, y = [s.center_m[0] - s.half_extent_m[0], s.center_m[0] + s.half_extent_m[0]], s.center_m[1]
            if y * ln.side > 0:
                overlap = min(xs[1], ln.x1_m) - max(xs[0], ln.x0_m)
                cands.append((overlap, s))
        if not cands or max(c[0] for c in cands) < 0:
            raise ConfigError(f"synthesise_plan: the scene has no handrail or table on the {'left' if ln.side > 0 else 'right'} "
                              f"beside x = {ln.x0_m:.2f}..{ln.x1_m:.2f} m for the {ln.limb} window")
        fixed[r] = _scene_grip(max(cands, key=lambda c: c[0])[1], hands)
    return fixed


def _built_supports(lines: Sequence[_SupportLine], place: Placement, used: set[int], settings: SynthesisSettings,
                    geometry: GeometryParams, hands: HandParams) -> list[Surface]:
    """A rail or table per support line: where its grasps are (a line no grasp uses: the generator's
    mid-range geometry), spanning its window and its grasps with ``support_margin_m`` to spare."""
    out = []
    for r, ln in enumerate(lines):
        xs = [ln.x0_m, ln.x1_m] + [float(place.hold_points_m[k, 0]) for k, h in enumerate(place.holds) if h.support == r]
        x0, x1 = min(xs) - settings.support_margin_m, max(xs) + settings.support_margin_m
        kind = settings.support_kinds.get(ln.limb, "handrail")
        if r in used:
            y_abs, z_grip = abs(float(place.support_yz_m[r, 0])), float(place.support_yz_m[r, 1])
        elif kind == "handrail":
            y_abs = float(np.mean(geometry.handrail_lateral_m))
            z_grip = float(np.mean(geometry.handrail_height_m)) + hands.contact_offset_m
        else:
            y_abs = float(np.mean(geometry.table_near_edge_m)) + hands.table_inset_m
            z_grip = float(np.mean(geometry.table_height_m)) + hands.contact_offset_m
        if kind == "handrail":
            r_m = geometry.handrail_radius_m
            out.append(handrail_surface(ln.side, x0, x1, lateral_m=y_abs, axis_z_m=z_grip - hands.contact_offset_m - r_m,
                                        radius_m=r_m))
        else:
            out.append(table_surface(ln.side, x0, x1, near_edge_m=max(y_abs - hands.table_inset_m, 0.0),
                                     depth_m=geometry.table_depth_m, top_m=z_grip - hands.contact_offset_m))
    # two windows of one hand on one side would build overlapping rails of one name: number them
    names: dict[str, int] = {}
    renamed = []
    for s in out:
        k = names.get(s.name, 0)
        names[s.name] = k + 1
        renamed.append(s if k == 0 else Surface(**{**s.to_dict(), "name": f"{s.name}_{k + 1}"}))
    return renamed


def _hold_spans(line: Timeline, place: Placement, limb: str) -> list[tuple[float, float, NDArray]]:
    """(start s, end s, world point) of each hold of ``limb``; a hold from the first pose starts at
    -inf, one to the last pose ends at +inf (held before and after the motion)."""
    n = len(line.tokens)
    shift = place.shift_s if place.shift_s is not None else np.zeros((len(place.holds), 2))
    return [(line.start_s[h.first] + shift[k, 0] if h.first > 0 else -np.inf,
             line.end_s[h.last] + shift[k, 1] if h.last < n - 1 else np.inf,
             place.hold_points_m[k]) for k, h in enumerate(place.holds) if h.limb == limb]


def _event_shifts(motion: Motion, place: Placement, line: Timeline, contacts: ContactConfig,
                  max_shift_s: float = MAX_EVENT_SHIFT_S) -> NDArray:
    """(H, 2) how much to move each hold's start and end so that the contact detector
    (``contacts``) sees them at the planned times: minus the lag between each planned event and
    the nearest detected one of its limb in ``motion`` (within ``max_shift_s``, else 0)."""
    tracks = detect_contacts(motion, contacts)
    out = np.zeros((len(place.holds), 2))
    n = len(line.tokens)
    for k, h in enumerate(place.holds):
        on_s, off_s = tracks.events_s(h.limb)
        for j, (planned, detected) in enumerate(((line.start_s[h.first] if h.first > 0 else None, on_s),
                                                 (line.end_s[h.last] if h.last < n - 1 else None, off_s))):
            if planned is None or detected.size == 0:
                continue
            lag = float(detected[np.argmin(np.abs(detected - planned))] - planned)
            if abs(lag) <= max_shift_s:
                out[k, j] = -lag
    return out


def _limb_path(times: NDArray, line: Timeline, place: Placement, limb: str, offsets_m: NDArray,
               lift_m: float) -> tuple[NDArray, NDArray]:
    """A limb's point (T, 3) and its hold track (T,).

    Knots: the hold point at each hold's start and end, and pelvis + the representative's offset
    at the middle of every pose in which the limb is free; a monotone cubic through them (at rest
    at each hold, never overshooting a knot: a swing foot never dips below the floor between its
    lift-off and its landing), plus a ``lift_m`` arc (:func:`lift_bump`) on each move off and onto
    a hold, so the limb clears the surface it leaves or lands on."""
    li = LIMBS.index(limb)
    spans = _hold_spans(line, place, limb)
    knots = [(float(a), p) for a, _, p in spans if np.isfinite(a)] + [(float(b), p) for _, b, p in spans if np.isfinite(b)]
    free = ~line.contact[:, li]
    knots += [(float(line.mid_s[i]), place.pelvis_m[i] + offsets_m[i, li]) for i in np.flatnonzero(free)]
    if not knots:  # held for the whole motion
        knots = [(float(times[0]), spans[0][2])]
    knots.sort(key=lambda k: k[0])
    kt = np.array([k[0] for k in knots])
    kp = np.stack([k[1] for k in knots])
    pos = pchip(kt, kp, times)
    held = np.zeros(len(times), dtype=bool)
    for a, b, p in spans:
        m = (times >= a) & (times < b)
        pos[m] = p
        held[m] = True
        j = np.searchsorted(kt, a) if np.isfinite(a) else None
        if j is not None and j > 0:  # onto the hold: from the knot before
            mm = (times >= kt[j - 1]) & (times < a)
            pos[mm, 2] += lift_m * lift_bump((times[mm] - kt[j - 1]) / (a - kt[j - 1]))
        j = np.searchsorted(kt, b, side="right") if np.isfinite(b) else None
        if j is not None and j < len(kt):  # off the hold: to the knot after
            mm = (times >= b) & (times < kt[j])
            pos[mm, 2] += lift_m * lift_bump((times[mm] - b) / (kt[j] - b))
    return pos, held


def _within_reach(place: Placement, line: Timeline, times: NDArray, upper: UpperBody, model: BodyModel,
                  margin_m: float = REACH_MARGIN_M) -> Placement:
    """The placement with each hand hold's point moved along the walk (x) into the range its
    shoulder reaches (``arm_m - margin_m``) at every frame of the hold, nearest its solved x; where
    no x is reachable for the whole hold (a hold longer than the arm allows), the middle of the
    least bad range (the IK then pulls the hand in; ``meta["ik_clamped_frames"]`` counts it)."""
    pts = place.hold_points_m.copy()
    r = model.arm_m - margin_m
    for k, h in enumerate(place.holds):
        if h.limb not in ("LH", "RH"):
            continue
        a = line.start_s[h.first] if h.first > 0 else -np.inf
        b = line.end_s[h.last] if h.last < len(line.tokens) - 1 else np.inf
        m = (times >= a) & (times < b)
        if not m.any():
            continue
        sh = upper.joints["shoulder_L" if h.limb == "LH" else "shoulder_R"][m]
        half = np.sqrt(np.maximum(r ** 2 - (pts[k, 1] - sh[:, 1]) ** 2 - (pts[k, 2] - sh[:, 2]) ** 2, 0.0))
        lo, hi = float(np.max(sh[:, 0] - half)), float(np.min(sh[:, 0] + half))
        pts[k, 0] = float(np.clip(pts[k, 0], lo, hi)) if lo <= hi else 0.5 * (lo + hi)
    return dataclasses.replace(place, hold_points_m=pts)


def _lean_to_reach(model: BodyModel, pelvis: NDArray, fwd: NDArray, left: NDArray, lean: NDArray,
                   targets: Mapping[str, NDArray], held: Mapping[str, NDArray], width: int,
                   margin_m: float = REACH_MARGIN_M, passes: int = 4,
                   max_extra_rad: float = PostureParams.max_side_lean_rad) -> tuple[NDArray, UpperBody]:
    """The trunk lean (T, 2) leaned further towards a held hand wherever its point is beyond the
    arm's reach from the shoulder (a hold longer than the arm covers: the trunk follows the hand
    instead of the hand sliding), the extra lean smoothed over ``width`` frames (a moving maximum,
    then a Hann average: never less than needed) and kept within ``max_extra_rad`` of the planned
    lean (the generator's largest posture lean: a hold longer than even that allows drifts, see
    :func:`~motionlm.synthesis.closed_loop.motion_checks`); and the trunk it gives."""
    r = model.arm_m - margin_m
    base = lean
    lean = lean.copy()
    upper = upper_body(model, pelvis, fwd, left, lean[:, 0], lean[:, 1])
    for _ in range(passes):
        extra = np.zeros_like(lean)
        for limb, suffix in (("LH", "L"), ("RH", "R")):
            d = targets[limb] - upper.joints[f"shoulder_{suffix}"]
            dist = np.linalg.norm(d, axis=1)
            excess = np.where(held[limb], np.maximum(dist - r, 0.0), 0.0) * 1.1
            move = d * (excess / np.maximum(dist, 1e-9))[:, None]  # how far the shoulder must follow the hand
            extra[:, 0] += np.sum(move * fwd, axis=1) / model.trunk_m
            extra[:, 1] += np.sum(move * left, axis=1) / model.trunk_m
        if not np.any(extra):
            break
        for j in range(2):
            pos, neg = np.maximum(extra[:, j], 0.0), np.maximum(-extra[:, j], 0.0)
            lean[:, j] += -opened_smooth(-pos, width) + opened_smooth(-neg, width)
        lean = np.clip(lean, base - max_extra_rad, base + max_extra_rad)
        upper = upper_body(model, pelvis, fwd, left, lean[:, 0], lean[:, 1])
    return lean, upper


def _held_beyond_reach(model: BodyModel, upper: UpperBody, targets: Mapping[str, NDArray],
                       held: Mapping[str, NDArray]) -> dict[str, int]:
    """Per hand, the frames of its holds whose point the arm does not reach even with the trunk
    leaned (the IK pulls the hand in there, so the hold drifts: a plan holding a hand for longer
    than the arm covers)."""
    out = {}
    for limb, suffix in (("LH", "L"), ("RH", "R")):
        dist = np.linalg.norm(targets[limb] - upper.joints[f"shoulder_{suffix}"], axis=1)
        out[limb] = int(np.sum(held[limb] & (dist > model.arm_m - 1e-9)))
    return out


def synthesise_plan(plan: Plan, task: Task, *, translation: TranslationModel, representatives: Mapping[str, object],
                    durations_s: Mapping[str, float] | None = None, scene: Sequence[Surface] | None = None,
                    fps: float = 100.0, skeletons: Mapping[str, object] | None = None, start_time_s: float = 0.0,
                    start_position_m: float = 0.0, settings: SynthesisSettings | None = None,
                    body: BodyParams | None = None, contacts: ContactConfig | None = None) -> Motion:
    """The whole-body motion of ``plan`` (see the module docstring).

    plan, task: a plan and the task it was planned for (its hand windows become the rails or
    tables of the scene). translation: the translation model the plan used (its
    ``subject_height_m_`` sizes the skeleton, times the plan's ``translation_scale`` for a robot).
    representatives: the catalogue's ``representatives_`` (token -> (12,) LF, RF, LH, RH relative to
    the pelvis, body frame); every plan token must have one. durations_s: support pose -> seconds
    (:func:`~motionlm.synthesis.closed_loop.support_durations_s` of the corpus; default
    :data:`DEFAULT_DURATIONS_S`). scene: surfaces to use instead of building them (the floor, and a
    rail or table beside each hand window: the hand holds on it); None builds them from the plan.
    fps: frame rate (Hz). skeletons: the catalogue's ``skeletons_`` (trunk lean per pose; default
    ``settings.trunk_lean_rad``). start_time_s, start_position_m: the first pose's start time and
    its CoM position along the walk (world x), to continue a walk. body: anthropometrics (default
    the generator's).

    Returns a Motion with ``contacts_truth`` = the holds as synthesised (where each limb rests) and
    meta holding ``plan_tokens``, ``plan_positions_m``, the planned times of every pose
    (``pose_start_s``, ``pose_end_s``), ``placement_residual_m`` (per pose, the largest distance
    between a held limb's representative offset and its hold point), ``com_error_at_poses_m``
    (per pose, the synthesised CoM's x at the pose's middle minus ``start_position_m`` + the
    planned position), ``ik_clamped_frames`` and ``held_beyond_reach_frames``.
    """
    settings = settings or SynthesisSettings()
    body = body or BodyParams()
    if not isinstance(fps, (int, float)) or not math.isfinite(fps) or fps < 20:
        raise ConfigError(f"synthesise_plan: fps must be a number >= 20 Hz, got {fps!r}")
    if len(plan.tokens) < 2:
        raise ConfigError(f"synthesise_plan: the plan has {len(plan.tokens)} pose(s); a motion needs at least 2")
    tokens = plan.tokens
    scale = float(plan.translation_scale)
    offsets = _representative_offsets(tokens, representatives, scale)
    # the pelvis is placed so that each pose's CoM (its skeleton's) is at the planned position
    com_off = _com_offsets(tokens, skeletons, scale)
    positions = tuple(float(p) for p in np.asarray(plan.positions_m()) - com_off)
    line = timeline(tokens, DEFAULT_DURATIONS_S if durations_s is None else durations_s, start_time_s=start_time_s,
                    stand_s=settings.stand_s)
    geometry, hands = GeometryParams(), HandParams()
    lines, hold_line = _hand_lines(line, task, positions, start_position_m)
    fixed = _fixed_from_scene(scene, lines, hands) if scene is not None else None
    ground_z = 0.0
    place = place_for_readback(line, offsets, positions, representatives, scale=scale, ground_z_m=ground_z,
                               hold_support=hold_line, n_supports=len(lines), fixed_support_yz_m=fixed,
                               start_position_m=start_position_m, position_weight=settings.position_weight)
    translation.scale(None)  # raises NotFittedError for a translation model that is not fitted
    model = BodyModel.of(body, translation.subject_height_m_ * scale)

    # ---- frames, the pelvis and the trunk ------------------------------------------------------
    n_frames = int(math.floor((line.end_s[-1] - start_time_s) * fps + 1e-9)) + 1
    times = start_time_s + np.arange(n_frames) / fps
    mids = line.mid_s
    pelvis = pchip(mids, place.pelvis_m, times)
    yaw = np.zeros(n_frames)
    fwd, left = heading_axes(yaw)
    lean = pchip(mids, _trunk_lean(tokens, skeletons, settings.trunk_lean_rad), times)

    contact_cfg = contacts or ContactConfig()
    pelvis_planned = pelvis

    def assemble(place: Placement) -> Motion:
        pelvis = pelvis_planned.copy()
        lean_p = lean
        # ---- feet and hands ------------------------------------------------------------------------
        points_target, held = {}, {}
        for limb in LIMBS:
            lift = settings.swing_lift_m if limb in ("LF", "RF") else settings.hand_lift_m
            points_target[limb], held[limb] = _limb_path(times, line, place, limb, offsets, lift * scale)
        soles = {f: points_target[f] for f in ("LF", "RF")}
        stance = {f: held[f] for f in ("LF", "RF")}
        liftoff, swing_s, order = [], [], []
        for foot in ("LF", "RF"):
            spans = _hold_spans(line, place, foot)
            if not spans:
                raise ConfigError(f"synthesise_plan: {foot} is never in contact in this plan; the synthesis walks, so "
                                  "every plan needs both feet on the ground at some point")
            for (_, b, _), (a, _, _) in zip(spans[:-1], spans[1:]):
                liftoff.append(float(b))
                swing_s.append(float(a - b))
                order.append(foot)
        by_time = np.argsort(liftoff, kind="stable")
        liftoff_a, swing_a = np.array(liftoff)[by_time], np.array(swing_s)[by_time]
        order_t = tuple(str(order[k]) for k in by_time)
        pre = preswing_profile(times, liftoff_a, swing_a, order_t, body)
        knee_min = {f: body.min_knee_flex_rad + (body.toe_off_knee_flex_rad - body.min_knee_flex_rad) * pre[f] for f in ("LF", "RF")}
        pitch = {f: body.toe_off_pitch_rad * pre[f] for f in ("LF", "RF")}
        # the pelvis no higher than the legs reach (a standing foot never slides): where the planned
        # height is above the reach, the reach opened and smoothed as the generator does
        reach = leg_reach_cap(model, body, pelvis[:, 2] + 1.0, soles=soles, stance=stance, knee_flex_min_rad=knee_min,
                              pelvis_uv=pelvis[:, :2], left=left)
        width = max(3, int(round(body.pelvis_smooth_s * fps)))
        pelvis[:, 2] = np.minimum(pelvis[:, 2], opened_smooth(reach, width))
        upper = upper_body(model, pelvis, fwd, left, lean_p[:, 0], lean_p[:, 1])
        place = _within_reach(place, line, times, upper, model)
        for limb in ("LH", "RH"):
            points_target[limb], held[limb] = _limb_path(times, line, place, limb, offsets, settings.hand_lift_m * scale)
        lean_f, upper = _lean_to_reach(model, pelvis, fwd, left, lean_p, points_target, held, width)

        solved = solve_body(model, pelvis=pelvis, yaw_rad=yaw, upper=upper, soles=soles, hands={h: points_target[h] for h in ("LH", "RH")},
                            foot_pitch_rad=pitch, knee_flex_min_rad=knee_min)
        joints = solved.joints
        skel = solved.stacked()
        com = com_of(joints)
        R = np.broadcast_to(np.eye(3), (n_frames, 3, 3)).copy()
        if scene is not None:
            surfaces = tuple(scene) if any(s.kind == "floor" for s in scene) else (floor(ground_z),) + tuple(scene)
        else:
            used = {h.support for h in place.holds if h.support >= 0}
            surfaces = (floor(ground_z),) + tuple(_built_supports(lines, place, used, settings, geometry, hands))
        points = {"LF": solved.soles["LF"], "RF": solved.soles["RF"], "LH": joints["hand_L"], "RH": joints["hand_R"],
                  "pelvis": joints["pelvis"]}
        truth = {"LF": stance["LF"], "RF": stance["RF"], "LH": held["LH"], "RH": held["RH"]}
        mid_idx = np.clip(np.round((mids - start_time_s) * fps).astype(int), 0, n_frames - 1)
        meta = {
            "source": f"synthesis/{task.name or plan.task_name or 'task'}",
            "generator": "motionlm.synthesis",
            "task": task.name or plan.task_name,
            "plan_tokens": list(tokens),
            "plan_positions_m": [round(float(p), 6) for p in plan.positions_m()],
            "pose_start_s": [round(float(t), 6) for t in line.start_s],
            "pose_end_s": [round(float(t), 6) for t in line.end_s],
            "placement_residual_m": [round(float(r), 6) for r in place.residual_m],
            "com_error_at_poses_m": [round(float(e), 6) for e in
                                     com[mid_idx, 0] - (start_position_m + np.asarray(plan.positions_m()))],
            "start_time_s": float(start_time_s),
            "start_position_m": float(start_position_m),
            "subject_height_m": round(model.height_m, 6),
            "subject_mass_kg": round(model.mass_kg, 6),
            "arm_length_m": round(model.arm_m, 6),
            "leg_length_m": round(model.leg_m, 6),
            "frame_rate_hz": float(fps),
            "direction": "forward",
            "supports": [s.kind for s in surfaces if s.kind in _HAND_KINDS],
            "ik_clamped_frames": dict(solved.clamped_frames),
            "held_beyond_reach_frames": _held_beyond_reach(model, upper, points_target, held),
        }
        return Motion(times_s=times, points_world_m=points, com_world_m=com, R_world_body=R, surfaces=surfaces,
                      skeleton=Skeleton(names=SKELETON_NAMES, parents=SKELETON_PARENTS, p_world_m=skel),
                      contacts_truth=truth, meta=meta)

    # two passes: the detector sees a lift-off or a landing a few frames from where the limb
    # actually leaves or lands; the second pass moves each limb's events by what the first pass's
    # detection showed, so the detected support intervals match the plan's
    first = assemble(place)
    return assemble(dataclasses.replace(place, shift_s=_event_shifts(first, place, line, contact_cfg)))


__all__ = ["DEFAULT_DURATIONS_S", "SynthesisSettings", "synthesise_plan"]
