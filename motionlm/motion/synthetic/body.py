"""The generator's body: one kinematic skeleton with fixed segment lengths, solved by IK.

Every point the corpus uses is a point of this skeleton: the soles (a fixed point of each rigid
foot), the hand centres (the end of each arm chain), the pelvis (the root) and the CoM (Winter's
segment masses over the skeleton's segments). Segment lengths are Winter's fractions of the
subject's height (:class:`BodyModel`) and never change within a motion:

- pelvis -> hip: ``hip_half`` along the pelvis' left axis (yaw only);
- hip -> knee -> ankle: two-link IK (the knee bends forward), never straighter than the plan's
  least knee flexion per frame (a straight knee is the IK's singularity); the foot pitches beyond
  its planned pitch only as far as that needs; where even the highest heel rise leaves the ankle
  out of reach the ankle is pulled towards the hip, so the shank never stretches (the count of
  such frames goes into the motion's meta; the pelvis height is planned so that it stays zero);
- ankle -> toe and the sole point: a rigid foot that points along the walk and raises its heel
  about the ball of the foot where the leg needs it (late stance, toe-off); the ``toe`` joint is
  that ball (the metatarsal heads, the end of Winter's foot segment), so it never sinks below the
  floor while the heel is up;
- pelvis -> neck -> head: the trunk, leaned forward and sideways;
- neck -> shoulder: ``shoulder_half`` along the trunk's left axis;
- shoulder -> elbow -> wrist -> hand: two-link IK to the hand centre (the elbow bends back and out),
  the wrist on the elbow-hand line; a hand target beyond reach is pulled in (counted in meta).

Frames are the walk's path frame: u along the walk, v to the walker's left, z up.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from motionlm.motion.com import winter_com
from motionlm.motion.synthetic.config import BodyParams

#: Skeleton joints and parents (drawn by motionlm.viz.skeleton, exported as TRC markers).
SKELETON_NAMES: tuple[str, ...] = (
    "pelvis", "hip_L", "knee_L", "ankle_L", "toe_L", "hip_R", "knee_R", "ankle_R", "toe_R",
    "neck", "head", "shoulder_L", "elbow_L", "wrist_L", "hand_L", "shoulder_R", "elbow_R", "wrist_R", "hand_R",
)
SKELETON_PARENTS: tuple[int, ...] = (-1, 0, 1, 2, 3, 0, 5, 6, 7, 0, 9, 9, 11, 12, 13, 9, 15, 16, 17)

#: The skeleton's segments as (Winter segment kind, proximal joint, distal joint); masses and CoM
#: positions are ``motionlm.motion.com.WINTER_SEGMENTS``.
SEGMENT_MASS_MODEL: tuple[tuple[str, str, str], ...] = (
    ("thigh", "hip_L", "knee_L"), ("thigh", "hip_R", "knee_R"),
    ("shank", "knee_L", "ankle_L"), ("shank", "knee_R", "ankle_R"),
    ("foot", "ankle_L", "toe_L"), ("foot", "ankle_R", "toe_R"),
    ("upper_arm", "shoulder_L", "elbow_L"), ("upper_arm", "shoulder_R", "elbow_R"),
    ("forearm", "elbow_L", "wrist_L"), ("forearm", "elbow_R", "wrist_R"),
    ("hand", "hand_L", "hand_L"), ("hand", "hand_R", "hand_R"),
    ("head", "head", "head"),
    ("trunk", "pelvis", "neck"),
)

UP = np.array([0.0, 0.0, 1.0])
SIDES = (("L", 1.0), ("R", -1.0))  # suffix, sign of the walker's left


@dataclass(frozen=True, slots=True)
class BodyModel:
    """Segment lengths (metres) of one subject: Winter's fractions of ``height_m``."""

    height_m: float
    mass_kg: float
    thigh_m: float
    shank_m: float
    ankle_m: float  # ankle joint above the sole
    foot_m: float  # heel to toe
    upper_arm_m: float
    forearm_m: float
    hand_m: float
    hip_half_m: float
    shoulder_half_m: float
    trunk_m: float
    head_m: float

    @classmethod
    def of(cls, body: BodyParams, height_m: float | None = None) -> "BodyModel":
        """The subject of ``body`` (or one of another height, mass scaled by height squared)."""
        h = body.subject_height_m if height_m is None else float(height_m)
        mass = body.subject_mass_kg * (h / body.subject_height_m) ** 2
        return cls(height_m=h, mass_kg=mass, thigh_m=body.thigh_frac * h, shank_m=body.shank_frac * h,
                   ankle_m=body.ankle_frac * h, foot_m=body.foot_frac * h, upper_arm_m=body.upper_arm_frac * h,
                   forearm_m=body.forearm_frac * h, hand_m=body.hand_frac * h,
                   hip_half_m=body.hip_half_width_frac * h, shoulder_half_m=body.shoulder_half_width_frac * h,
                   trunk_m=body.trunk_frac * h, head_m=body.head_frac * h)

    @property
    def leg_m(self) -> float:
        """Hip to ankle, fully extended."""
        return self.thigh_m + self.shank_m

    def hip_ankle_m(self, knee_flex_rad: NDArray) -> NDArray:
        """Hip-to-ankle distance at a knee flexion (law of cosines; any shape, 0 = straight leg).
        Capping the leg's extension by it keeps the knee off the straight knee's singularity,
        where a millimetre of hip-to-ankle distance turns the knee by degrees."""
        t, s = self.thigh_m, self.shank_m
        return np.sqrt(t ** 2 + s ** 2 + 2.0 * t * s * np.cos(np.asarray(knee_flex_rad, dtype=np.float64)))

    @property
    def arm_m(self) -> float:
        """Shoulder to hand centre, fully extended (upper arm + forearm + hand)."""
        return self.upper_arm_m + self.forearm_m + self.hand_m

    def foot_points(self, sole_flat: NDArray, pitch_rad: NDArray) -> dict[str, NDArray]:
        """Ankle, toe and sole point of a rigid foot (path frame) whose flat sole point would be
        ``sole_flat`` (..., 3), pitched by ``pitch_rad`` (...,): a positive pitch raises the heel
        about the ball of the foot (a quarter foot ahead of the sole point: late stance, toe-off),
        a negative one raises the toes about the heel (heel strike)."""
        pitch = np.asarray(pitch_rad, dtype=np.float64)[..., None]
        L, h = self.foot_m, self.ankle_m
        up_heel = pitch >= 0
        # pivot and offsets (forward, up) of ankle, toe and sole point from it
        ball = sole_flat + np.array([0.25 * L, 0.0, 0.0])
        heel = sole_flat - np.array([0.25 * L, 0.0, 0.0])
        pivot = np.where(up_heel, ball, heel)
        c, s = np.cos(pitch), np.sin(pitch)  # heel up: points behind the pivot rise; toe up: points ahead rise

        def rotated(dx_ball: float, dz: float) -> NDArray:
            dx = np.where(up_heel, dx_ball, dx_ball + 0.5 * L)  # the same point measured from the heel
            x = dx * c + dz * s
            z = -dx * s + dz * c
            return pivot + np.concatenate([x, np.zeros_like(x), z], axis=-1)

        # the "toe" joint is the ball of the foot (the metatarsal heads, where Winter's foot segment
        # ends): the foot has no toe joint, so a point ahead of the ball would sink below the floor
        # while the heel is up
        return {"ankle": rotated(-0.5 * L, h), "toe": rotated(0.0, 0.0), "sole": rotated(-0.25 * L, 0.0)}

    def foot_offsets(self, pitch_rad: NDArray) -> dict[str, NDArray]:
        """Ankle, toe and sole point relative to the flat sole point, per pitch (K,) -> (K, 3) each:
        the same for every frame, so a pitch search over many frames adds these to the soles."""
        return {k: v[0] for k, v in self.foot_points(np.zeros((1, 3)), np.asarray(pitch_rad, dtype=float)[None, :]).items()}


#: The foot pitches tried per frame, per branch in order of size (radians): the heel up about the
#: ball (+, up to 1 rad) and the toes up about the heel (-, up to 0.35 rad). The least pitch that
#: lets the leg reach its ankle is interpolated between two neighbours, so it changes continuously.
HEEL_UP_GRID_RAD = np.linspace(0.0, 1.0, 81)
TOE_UP_GRID_RAD = -np.linspace(0.0, 0.35, 29)


def least_foot_pitch(model: BodyModel, sole_flat: NDArray, hip: NDArray, reach_m: NDArray) -> NDArray:
    """The least foot pitch (n,) that brings the ankle of a foot whose flat sole point is
    ``sole_flat`` (n, 3) within ``reach_m`` (n,) of ``hip`` (n, 3): the smaller of the heel rise
    and the toe rise that does, linearly interpolated in the hip-to-ankle distance between grid
    pitches (a continuous function of the targets: no jumps of a grid step). Where neither
    reaches, the largest heel rise (the caller pulls the ankle in)."""
    rows = np.arange(len(hip))
    best, best_abs = np.full(len(hip), HEEL_UP_GRID_RAD[-1]), np.full(len(hip), np.inf)
    for grid in (HEEL_UP_GRID_RAD, TOE_UP_GRID_RAD):
        ankle = sole_flat[:, None, :] + model.foot_offsets(grid)["ankle"][None]
        excess = np.linalg.norm(ankle - hip[:, None, :], axis=-1) - reach_m[:, None]  # (n, K), <= 0 fits
        fits = excess <= 0.0
        k = np.maximum(np.argmax(fits, axis=1), 1)  # grid[0] = 0, the flat foot, does not fit here
        e0, e1 = excess[rows, k - 1], excess[rows, k]
        pitch = grid[k - 1] + np.clip(e0 / np.maximum(e0 - e1, 1e-12), 0.0, 1.0) * (grid[k] - grid[k - 1])
        better = fits.any(axis=1) & (np.abs(pitch) < best_abs)
        best, best_abs = np.where(better, pitch, best), np.where(better, np.abs(pitch), best_abs)
    return best


def two_link_ik(root: NDArray, target: NDArray, l1: float, l2: float, hint: NDArray) -> NDArray:
    """Middle joint (knee, elbow) of a two-link chain from ``root`` to ``target``.

    root, target: (T, 3); hint: (T, 3) or (3,), the direction the joint bends towards. The target
    must lie within reach (callers pull it in with :func:`pull_within`); a target beyond reach would
    put the middle joint on the straight line and leave the distal link short of it. Returns (T, 3).
    """
    d_vec = target - root
    d = np.linalg.norm(d_vec, axis=-1, keepdims=True)
    e = d_vec / np.maximum(d, 1e-9)
    dc = np.clip(d, abs(l1 - l2) + 1e-9, l1 + l2)
    a = (l1 ** 2 - l2 ** 2 + dc ** 2) / (2 * dc)
    h = np.sqrt(np.maximum(l1 ** 2 - a ** 2, 0.0))
    hint = np.broadcast_to(hint, d_vec.shape)
    n = hint - np.sum(hint * e, axis=-1, keepdims=True) * e
    n = n / np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), 1e-9)
    return root + a * e + h * n


def pull_within(root: NDArray, target: NDArray, reach_m: float | NDArray) -> tuple[NDArray, NDArray]:
    """``target`` (T, 3) pulled towards ``root`` where it lies beyond ``reach_m`` (a float or (T,));
    and the (T,) mask of the frames that needed it."""
    d_vec = target - root
    d = np.linalg.norm(d_vec, axis=-1)
    over = d > reach_m
    scale = np.where(over, reach_m / np.maximum(d, 1e-12), 1.0)
    return root + d_vec * scale[:, None], over


def heading_axes(yaw_rad: NDArray) -> tuple[NDArray, NDArray]:
    """Forward and left unit vectors (T, 3) of the pelvis heading in the path frame."""
    c, s = np.cos(yaw_rad), np.sin(yaw_rad)
    z = np.zeros_like(yaw_rad)
    return np.stack([c, s, z], axis=1), np.stack([-s, c, z], axis=1)


def trunk_axes(fwd: NDArray, left: NDArray, lean_fwd_rad: NDArray, lean_side_rad: NDArray) -> tuple[NDArray, NDArray]:
    """The trunk's unit axis (pelvis -> neck) leaned forward by ``lean_fwd_rad`` and towards the
    walker's left by ``lean_side_rad``, and the shoulder line's left axis (orthogonal to it)."""
    d = np.tan(lean_fwd_rad)[:, None] * fwd + np.tan(lean_side_rad)[:, None] * left + UP
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    lt = left - np.sum(left * d, axis=1, keepdims=True) * d
    lt /= np.linalg.norm(lt, axis=1, keepdims=True)
    return d, lt


@dataclass(frozen=True, slots=True)
class UpperBody:
    """The trunk of a pelvis trajectory: neck, head and shoulders (T, 3), and its axis (T, 3)."""

    joints: dict[str, NDArray]
    trunk_dir: NDArray  # unit axis pelvis -> neck (the elbows hang along it)


def upper_body(model: BodyModel, pelvis: NDArray, fwd: NDArray, left: NDArray, lean_fwd_rad: NDArray,
               lean_side_rad: NDArray) -> UpperBody:
    """Neck, head and both shoulders of a pelvis trajectory and trunk lean (computed once and
    shared by the hand planner and :func:`solve_body`)."""
    d, lt = trunk_axes(fwd, left, lean_fwd_rad, lean_side_rad)
    neck = pelvis + model.trunk_m * d
    joints = {"neck": neck, "head": neck + model.head_m * d}
    for suffix, side in SIDES:
        joints[f"shoulder_{suffix}"] = neck + side * model.shoulder_half_m * lt
    return UpperBody(joints=joints, trunk_dir=d)


def hips(model: BodyModel, pelvis: NDArray, left: NDArray) -> dict[str, NDArray]:
    return {f"hip_{suffix}": pelvis + side * model.hip_half_m * left for suffix, side in SIDES}


@dataclass(frozen=True, slots=True)
class SolvedBody:
    """The skeleton (T, J, 3) in SKELETON_NAMES order, the soles actually reached, and the IK clamps."""

    joints: dict[str, NDArray]
    soles: dict[str, NDArray]  # "LF", "RF"
    clamped_frames: dict[str, int]  # limb -> frames whose target was beyond reach

    def stacked(self) -> NDArray:
        return np.stack([self.joints[name] for name in SKELETON_NAMES], axis=1)


def solve_body(model: BodyModel, *, pelvis: NDArray, yaw_rad: NDArray, upper: UpperBody,
               soles: dict[str, NDArray], hands: dict[str, NDArray],
               foot_pitch_rad: dict[str, NDArray] | None = None,
               knee_flex_min_rad: dict[str, NDArray] | None = None) -> SolvedBody:
    """The whole skeleton from the pelvis, its trunk (:func:`upper_body`), the sole targets
    (LF, RF) and the hand targets (LH, RH), all (T, 3) in the path frame. Segment lengths are exact.

    foot_pitch_rad: per foot (T,), the planned pitch of each foot (default flat); a foot pitches
    further (heel up about the ball, or toes up about the heel) only where its leg would otherwise
    bend its knee less than ``knee_flex_min_rad`` (per foot (T,), default 0: a straight leg)."""
    fwd, left = heading_axes(yaw_rad)
    joints: dict[str, NDArray] = {"pelvis": pelvis}
    joints.update(hips(model, pelvis, left))
    joints.update(upper.joints)
    clamped: dict[str, int] = {}
    reached: dict[str, NDArray] = {}
    for limb, suffix in (("LF", "L"), ("RF", "R")):
        hip = joints[f"hip_{suffix}"]
        # where the planned pitch leaves the ankle beyond the leg's reach at its least knee
        # flexion, the least foot pitch that brings it within (most frames need none, so the
        # pitch is searched only where it is needed)
        reach = model.hip_ankle_m(np.zeros(len(hip)) if knee_flex_min_rad is None else knee_flex_min_rad[limb])
        planned = np.zeros(len(hip)) if foot_pitch_rad is None else foot_pitch_rad[limb]
        foot = model.foot_points(soles[limb], planned)
        need = np.flatnonzero(np.linalg.norm(foot["ankle"] - hip, axis=-1) > reach)
        if need.size:
            pitch = least_foot_pitch(model, soles[limb][need], hip[need], reach[need])
            for name, arr in model.foot_points(soles[limb][need], pitch).items():
                foot[name][need] = arr
        ankle, _ = pull_within(hip, foot["ankle"], reach)
        shift = ankle - foot["ankle"]  # zero (but for the pitch interpolation's microns) unless even
        # the highest heel rise was not enough
        clamped[limb] = int(np.sum(np.linalg.norm(shift, axis=-1) > 1e-4))
        knee = two_link_ik(hip, ankle, model.thigh_m, model.shank_m, fwd)
        joints.update({f"knee_{suffix}": knee, f"ankle_{suffix}": ankle, f"toe_{suffix}": foot["toe"] + shift})
        reached[limb] = foot["sole"] + shift
    l2 = model.forearm_m + model.hand_m
    for limb, suffix, side in (("LH", "L", 1.0), ("RH", "R", -1.0)):
        sh = joints[f"shoulder_{suffix}"]
        hand, over = pull_within(sh, hands[limb], model.arm_m - 1e-9)
        clamped[limb] = int(over.sum())
        # the elbow bends back and a little out: a horizontal hint, so it is never near the line
        # from shoulder to hand (the hand is always below the shoulder) and the elbow never flips
        # about that line (a hint with a downward part lies near it when the hand is behind the
        # shoulder and out to the side, as on releasing a rail, and swung the elbow at 15-30 m/s)
        elbow = two_link_ik(sh, hand, model.upper_arm_m, l2, -0.6 * fwd + 0.3 * side * left)
        wrist = elbow + (hand - elbow) * (model.forearm_m / l2)
        joints.update({f"elbow_{suffix}": elbow, f"wrist_{suffix}": wrist, f"hand_{suffix}": hand})
    return SolvedBody(joints=joints, soles=reached, clamped_frames=clamped)


def com_from_skeleton(p_world_m: NDArray) -> NDArray:
    """Whole-body CoM (T, 3) from skeleton joints (T, J, 3) in SKELETON_NAMES order."""
    return com_of({name: p_world_m[:, i] for i, name in enumerate(SKELETON_NAMES)})


def com_of(joints: dict[str, NDArray]) -> NDArray:
    """Whole-body CoM (T, 3) from joints by name (Winter's segment masses over SEGMENT_MASS_MODEL)."""
    return winter_com([(kind, joints[prox], joints[dist]) for kind, prox, dist in SEGMENT_MASS_MODEL])


__all__ = [
    "BodyModel", "HEEL_UP_GRID_RAD", "SEGMENT_MASS_MODEL", "TOE_UP_GRID_RAD", "SKELETON_NAMES", "SKELETON_PARENTS", "SolvedBody", "com_from_skeleton",
    "UpperBody", "com_of", "heading_axes", "hips", "least_foot_pitch", "pull_within", "solve_body", "trunk_axes", "two_link_ik", "upper_body",
]
