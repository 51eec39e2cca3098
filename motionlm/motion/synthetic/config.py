"""Every parameter of the synthetic generator, in one typed config (units in the names).

It is the schema of ``conf/data/synthetic.yaml`` (a Hydra structured config: that file holds only
``source``; a test composes it and compares with ``SyntheticConfig()``). ``SyntheticConfig.from_dict``
builds it from a resolved mapping and rejects unknown keys and ill-typed values with a ConfigError
naming the key (:mod:`motionlm._config`). Ranges ``(low, high)`` are drawn uniformly per trial. The facts
behind the defaults are in ``shared/docs/gait-facts.md``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Mapping

from motionlm.errors import ConfigError

Range = tuple[float, float]


@dataclass(frozen=True, kw_only=True)
class GaitParams:
    """One gait class. Lengths are for the default subject (``body.subject_height_m``); other
    subjects' lengths scale with their height."""

    cadence_steps_per_min: Range
    step_length_m: Range
    double_support_frac: Range  # total double support per gait cycle (two phases)
    step_width_m: Range  # lateral distance between the feet's lines
    step_width_sd_m: float  # SD of a foot's lateral placement about its line, step to step
    swing_height_m: Range  # sole clearance at mid-swing
    swing_lateral_arc_m: float  # outward arc of a swing foot at mid-swing (passing the stance foot)
    trunk_lean_rad: Range  # forward lean of the trunk
    com_speed_swing_frac: Range  # CoM forward speed = mean * (1 - a cos(step phase)), a drawn here
    com_bob_m: Range  # planned CoM rise and fall per step (the legs' reach may lower it further)
    arm_swing_scale: float = 1.0  # free-arm swing relative to hands.swing_amplitude_rad (less when balancing or holding)
    step_jitter_frac: float = 0.03  # per-step relative jitter of length and duration


@dataclass(frozen=True, kw_only=True)
class TaskSpec:
    """One of the seven tasks: its gait class, whether it is on the beam, and its hand supports.

    ``supports``: surface kinds beside the walkway; the first stands on the world's +y side, the
    second (if any) on the -y side.
    """

    gait: str
    beam: bool
    supports: tuple[str, ...] = ()


@dataclass(frozen=True, kw_only=True)
class GeometryParams:
    """Scene geometry (metres). Ranges are drawn per trial."""

    walk_length_m: Range = (3.0, 4.0)
    handrail_height_m: Range = (0.86, 0.97)  # top of the rail (building codes)
    handrail_radius_m: float = 0.02
    handrail_lateral_m: Range = (0.40, 0.48)  # rail axis from the walk line
    table_height_m: Range = (0.72, 0.76)
    table_near_edge_m: Range = (0.30, 0.36)  # near edge of the table top from the walk line
    table_depth_m: float = 0.6
    beam_height_m: float = 0.10
    beam_width_m: float = 0.10
    beam_tandem_gap_m: Range = (0.24, 0.30)  # standing on the beam: feet in tandem, centres this far apart
    support_start_m: Range = (0.6, 1.2)  # a hand support begins this far after the walk start
    support_end_m: Range = (0.6, 1.2)  # and ends this far before the walk end
    support_stagger_m: float = 0.15  # two supports of one task: each end within this of the other's


@dataclass(frozen=True, kw_only=True)
class HandParams:
    """How hands use supports (always within reach) and swing when free.

    Reach fractions are shoulder-to-hand distances over the arm's length (upper arm + forearm +
    hand): a grasp is placed ahead of the shoulder at ``grasp_reach_frac``, held while the shoulder
    passes over it, and released before the distance exceeds ``release_reach_frac``.
    """

    grasp_reach_frac: Range = (0.74, 0.82)
    release_reach_frac: Range = (0.85, 0.91)
    move_swing_frac: Range = (0.9, 1.3)  # a hand move lasts this share of the leg swing it is timed on
    move_max_s: float = 0.5  # ... but at most this long (a slow beam gait's long swings do not slow the hand)
    phase_offset_frac: float = 0.2  # a move starts this share of a swing after that leg's toe-off
    phase_jitter_s: float = 0.05  # std of a move's start around it: coordinated, not locked
    ipsilateral_frac: float = 0.4  # share of moves timed on the same-side leg (drawn per move)
    min_hold_s: float = 0.2  # a grasp is held at least this long
    event_gap_s: float = 0.07  # a hand grasps or releases at least this long before or after a foot event
    grasp_jitter_m: float = 0.015  # lateral scatter of grasps on a table (clipped to 1 cm on a rail)
    table_inset_m: float = 0.06  # a hand presses this far inside the table's near edge
    lift_m: float = 0.08  # arc height of a hand move (clear of the support: a capture system sees it leave)
    contact_offset_m: float = 0.01  # hand-centre distance to the surface while holding
    edge_margin_m: float = 0.10  # grasps stay this far inside the support's ends
    swing_amplitude_rad: float = 0.20  # free arm: shoulder flexion amplitude, opposite to the legs
    elbow_flex_rad: float = 0.3  # free arm: elbow flexion at rest
    shoulder_rest_rad: float = 0.05  # free arm: shoulder flexion at rest (< 0: the upper arm hangs a little back)


@dataclass(frozen=True, kw_only=True)
class PostureParams:
    """How the body adapts to reach a support beside it: knees bend (pelvis drop), the trunk leans
    forward and to the side. Chosen per trial, the least that brings the support within
    ``base_reach_frac`` of the arm's length directly beside the shoulder."""

    base_reach_frac: float = 0.70
    max_pelvis_drop_m: float = 0.1
    max_side_lean_rad: float = 0.35
    max_extra_lean_rad: float = 0.45  # extra forward trunk lean
    ramp_m: float = 0.8  # the posture blends in and out over this much walk


@dataclass(frozen=True, kw_only=True)
class BodyParams:
    """Anthropometrics (Winter, as the MMM model uses): segment lengths as fractions of body height."""

    subject_height_m: float = 1.75
    subject_mass_kg: float = 70.0
    thigh_frac: float = 0.245
    shank_frac: float = 0.246
    ankle_frac: float = 0.039  # ankle to sole
    foot_frac: float = 0.152  # heel to toe
    upper_arm_frac: float = 0.188
    forearm_frac: float = 0.145
    hand_frac: float = 0.054  # wrist to hand centre
    hip_half_width_frac: float = 0.052
    shoulder_half_width_frac: float = 0.12
    trunk_frac: float = 0.288  # pelvis to the shoulder line
    head_frac: float = 0.10  # shoulder line to the head's centre
    toe_off_skip: float = 0.15  # the swing foot's min-jerk path starts this far in (speed at toe-off)
    heel_strike_skip: float = 0.08  # ... and ends this far before its end (speed at heel strike)
    lift_power: float = 0.6  # swing clearance arc sin(pi tau)^power (lower: quicker lift, firmer landing)
    knee_flex_m: float = 0.04  # the standing hip sits this much below full leg extension
    min_knee_flex_rad: float = 0.17  # the knee never straightens beyond this (Winter: about 5-10 deg in stance)
    toe_off_knee_flex_rad: float = 0.45  # ... nor, at toe-off, beyond this (Winter: about 40 deg), smoothly in between
    leg_reach_margin_m: float = 0.008  # the pelvis plan keeps hip-to-ankle this much below the least knee flexion's
    toe_off_pitch_rad: float = 0.4  # planned heel rise about the ball at toe-off (more where the knee needs it)
    heel_rise_swing_frac: float = 0.6  # the heel rises over this share of the coming swing's duration before toe-off
    heel_lower_swing_frac: float = 0.5  # ... and the swing foot levels over this share of the swing after it
    max_heel_rise_rad: float = 0.6  # the pelvis plan lets a foot raise its heel this far (late stance, toe-off)
    max_toe_rise_rad: float = 0.35  # ... and its toes this far about the heel (heel strike)
    pelvis_smooth_s: float = 0.16  # the pelvis height follows the legs' reach, opened and smoothed over this
    sway_gain: float = 0.35  # lateral CoM shift towards the stance foot (fraction)
    yaw_gain_rad_per_m: float = 0.08  # pelvis yaw per metre of fore-aft foot separation


GAIT_CLASSES_DEFAULT: dict[str, GaitParams] = {
    "level": GaitParams(cadence_steps_per_min=(100.0, 120.0), step_length_m=(0.62, 0.70),
                        double_support_frac=(0.20, 0.26), step_width_m=(0.08, 0.14), step_width_sd_m=0.018,
                        swing_height_m=(0.06, 0.09), swing_lateral_arc_m=0.01, trunk_lean_rad=(0.02, 0.06),
                        com_speed_swing_frac=(0.05, 0.09), com_bob_m=(0.034, 0.044),
                        arm_swing_scale=1.0),
    "supported": GaitParams(cadence_steps_per_min=(90.0, 110.0), step_length_m=(0.55, 0.66),
                            double_support_frac=(0.22, 0.30), step_width_m=(0.08, 0.14), step_width_sd_m=0.018,
                            swing_height_m=(0.06, 0.09), swing_lateral_arc_m=0.01, trunk_lean_rad=(0.04, 0.08),
                            com_speed_swing_frac=(0.05, 0.09), com_bob_m=(0.028, 0.042),
                        arm_swing_scale=0.5),
    "beam": GaitParams(cadence_steps_per_min=(65.0, 85.0), step_length_m=(0.35, 0.48),
                       double_support_frac=(0.30, 0.42), step_width_m=(0.0, 0.02), step_width_sd_m=0.004,
                       swing_height_m=(0.06, 0.09), swing_lateral_arc_m=0.05, trunk_lean_rad=(0.06, 0.12),
                       com_speed_swing_frac=(0.06, 0.12), com_bob_m=(0.015, 0.03),
                        arm_swing_scale=0.4),
    "beam_slow": GaitParams(cadence_steps_per_min=(50.0, 65.0), step_length_m=(0.30, 0.42),
                            double_support_frac=(0.36, 0.50), step_width_m=(0.0, 0.02), step_width_sd_m=0.004,
                            swing_height_m=(0.06, 0.09), swing_lateral_arc_m=0.05, trunk_lean_rad=(0.08, 0.14),
                            com_speed_swing_frac=(0.06, 0.12), com_bob_m=(0.01, 0.025),
                        arm_swing_scale=0.3),
}

TASKS_DEFAULT: dict[str, TaskSpec] = {
    "walk": TaskSpec(gait="level", beam=False),
    "handrail": TaskSpec(gait="supported", beam=False, supports=("handrail",)),
    "table": TaskSpec(gait="supported", beam=False, supports=("table",)),
    "beam_handrail": TaskSpec(gait="beam", beam=True, supports=("handrail",)),
    "beam_table": TaskSpec(gait="beam", beam=True, supports=("table",)),
    "handrail_table": TaskSpec(gait="supported", beam=False, supports=("handrail", "table")),
    "beam_handrail_table": TaskSpec(gait="beam_slow", beam=True, supports=("handrail", "table")),
}

HAND_SUPPORT_KINDS = ("handrail", "table")


@dataclass(frozen=True, kw_only=True)
class SyntheticConfig:
    """Every parameter of the generator. ``conf/data/synthetic.yaml`` holds the same defaults."""

    trials_per_task: int = 20
    mirror_pairs: bool = False  # opt-in: odd trials replay the previous trial's draws walked the other way
    subject_heights_m: tuple[float, ...] = ()  # () = one subject (body.subject_height_m); else trials cycle over these
    frame_rate_hz: float = 100.0
    stand_start_s: Range = (0.6, 1.0)
    stand_end_s: Range = (0.6, 1.0)
    noise_std_m: float = 0.002
    noise_corr_s: float = 0.03
    tasks: dict[str, TaskSpec] = field(default_factory=lambda: dict(TASKS_DEFAULT))
    gaits: dict[str, GaitParams] = field(default_factory=lambda: dict(GAIT_CLASSES_DEFAULT))
    geometry: GeometryParams = field(default_factory=GeometryParams)
    hands: HandParams = field(default_factory=HandParams)
    posture: PostureParams = field(default_factory=PostureParams)
    body: BodyParams = field(default_factory=BodyParams)

    def __post_init__(self) -> None:
        object.__setattr__(self, "subject_heights_m", tuple(float(h) for h in self.subject_heights_m))
        _validate(self)

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "SyntheticConfig":
        """Build from a plain mapping (e.g. ``OmegaConf.to_container(cfg.data)``): the one typed
        checker of :mod:`motionlm._config` (a wrong type or an unknown key raises ConfigError naming
        the key; keys absent keep their defaults). The keys ``source``, ``name`` and ``n_motions``
        (the data config's, not the generator's) are ignored."""
        from motionlm._config import build

        d = {k: v for k, v in dict(d).items() if k not in ("source", "name", "n_motions")}
        return build(cls, d, where="data")

    def to_dict(self) -> dict[str, Any]:
        return _plain(dataclasses.asdict(self))

    def subject_height_for(self, key: int) -> float:
        """The height of the subject who walks trial ``key`` (trials cycle over subject_heights_m)."""
        if not self.subject_heights_m:
            return self.body.subject_height_m
        return self.subject_heights_m[key % len(self.subject_heights_m)]


def _plain(x: Any) -> Any:
    if isinstance(x, Mapping):
        return {str(k): _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    return x


def _check_range(r: Range, where: str, *, lo: float = -math.inf, hi: float = math.inf) -> None:
    a, b = r
    if not (math.isfinite(a) and math.isfinite(b)) or a > b:
        raise ConfigError(f"{where}: expected low <= high (finite), got [{a}, {b}]")
    if a < lo or b > hi:
        raise ConfigError(f"{where}: [{a}, {b}] must lie within [{lo}, {hi}]")


def _check_pos(x: float, where: str, *, allow_zero: bool = False) -> None:
    if not math.isfinite(x) or x < 0 or (x == 0 and not allow_zero):
        raise ConfigError(f"{where}: expected a {'non-negative' if allow_zero else 'positive'} number, got {x}")


def _check_share(x: float, where: str, lo: float = 0.0, hi: float = 1.0) -> None:
    if not (math.isfinite(x) and lo <= x <= hi):
        raise ConfigError(f"{where}: expected a number in [{lo}, {hi}], got {x}")


def _validate(cfg: SyntheticConfig) -> None:
    if isinstance(cfg.trials_per_task, bool) or not isinstance(cfg.trials_per_task, int) or cfg.trials_per_task < 1:
        raise ConfigError(f"data.trials_per_task: expected an integer >= 1, got {cfg.trials_per_task!r}")
    _check_pos(cfg.frame_rate_hz, "data.frame_rate_hz")
    if cfg.frame_rate_hz < 20:
        raise ConfigError(f"data.frame_rate_hz: {cfg.frame_rate_hz} Hz is too coarse for gait; use >= 20 (the paper: 100)")
    for h in cfg.subject_heights_m:
        if not 1.2 <= h <= 2.2:
            raise ConfigError(f"data.subject_heights_m: {h} m is outside the adult range the gait model covers (1.2..2.2 m)")
    _check_range(cfg.stand_start_s, "data.stand_start_s", lo=0.1)
    _check_range(cfg.stand_end_s, "data.stand_end_s", lo=0.1)
    _check_pos(cfg.noise_std_m, "data.noise_std_m", allow_zero=True)
    if cfg.noise_std_m > 0.01:
        raise ConfigError(f"data.noise_std_m: {cfg.noise_std_m} m is more than optical motion capture's few millimetres (<= 0.01)")
    _check_pos(cfg.noise_corr_s, "data.noise_corr_s", allow_zero=True)
    if not cfg.tasks:
        raise ConfigError("data.tasks: at least one task is needed")
    for name, g in cfg.gaits.items():
        w = f"data.gaits.{name}"
        _check_range(g.cadence_steps_per_min, f"{w}.cadence_steps_per_min", lo=20, hi=200)
        _check_range(g.step_length_m, f"{w}.step_length_m", lo=0.1, hi=1.0)
        _check_range(g.double_support_frac, f"{w}.double_support_frac", lo=0.02, hi=0.8)
        _check_range(g.step_width_m, f"{w}.step_width_m", lo=0.0, hi=0.4)
        _check_range(g.swing_height_m, f"{w}.swing_height_m", lo=0.02, hi=0.3)
        _check_range(g.trunk_lean_rad, f"{w}.trunk_lean_rad", lo=-0.2, hi=0.8)
        _check_range(g.com_speed_swing_frac, f"{w}.com_speed_swing_frac", lo=0.0, hi=0.5)
        _check_range(g.com_bob_m, f"{w}.com_bob_m", lo=0.0, hi=0.1)
        _check_share(g.arm_swing_scale, f"{w}.arm_swing_scale", 0.0, 2.0)
        _check_share(g.step_width_sd_m, f"{w}.step_width_sd_m", 0.0, 0.05)
        _check_share(g.swing_lateral_arc_m, f"{w}.swing_lateral_arc_m", 0.0, 0.15)
        if not 0 <= g.step_jitter_frac < 0.3:
            raise ConfigError(f"{w}.step_jitter_frac: expected 0 <= x < 0.3, got {g.step_jitter_frac}")
    for name, t in cfg.tasks.items():
        if t.gait not in cfg.gaits:
            raise ConfigError(f"data.tasks.{name}.gait: {t.gait!r} is not a gait class; known: {sorted(cfg.gaits)}")
        if len(t.supports) > 2:
            raise ConfigError(f"data.tasks.{name}.supports: at most two (one per side), got {list(t.supports)}")
        for s in t.supports:
            if s not in HAND_SUPPORT_KINDS:
                raise ConfigError(f"data.tasks.{name}.supports: {s!r} is not a hand support; use {HAND_SUPPORT_KINDS}")
    geo = cfg.geometry
    _check_range(geo.walk_length_m, "data.geometry.walk_length_m", lo=1.0, hi=50.0)
    _check_range(geo.handrail_height_m, "data.geometry.handrail_height_m", lo=0.3, hi=1.5)
    _check_range(geo.handrail_lateral_m, "data.geometry.handrail_lateral_m", lo=0.2, hi=1.0)
    _check_range(geo.table_height_m, "data.geometry.table_height_m", lo=0.3, hi=1.5)
    _check_range(geo.table_near_edge_m, "data.geometry.table_near_edge_m", lo=0.1, hi=1.0)
    _check_range(geo.beam_tandem_gap_m, "data.geometry.beam_tandem_gap_m", lo=0.06, hi=0.6)
    _check_range(geo.support_start_m, "data.geometry.support_start_m", lo=0.0)
    _check_range(geo.support_end_m, "data.geometry.support_end_m", lo=0.0)
    _check_pos(geo.support_stagger_m, "data.geometry.support_stagger_m", allow_zero=True)
    for key in ("handrail_radius_m", "table_depth_m", "beam_height_m", "beam_width_m"):
        _check_pos(getattr(geo, key), f"data.geometry.{key}")
    if geo.support_start_m[1] + geo.support_end_m[1] + 0.5 > geo.walk_length_m[0]:
        raise ConfigError("data.geometry: support_start_m + support_end_m leave less than 0.5 m of support on the "
                          f"shortest walk ({geo.walk_length_m[0]} m); shorten them or lengthen walk_length_m")
    h = cfg.hands
    _check_range(h.grasp_reach_frac, "data.hands.grasp_reach_frac", lo=0.3, hi=0.97)
    _check_range(h.release_reach_frac, "data.hands.release_reach_frac", lo=0.3, hi=0.97)
    if h.release_reach_frac[0] < h.grasp_reach_frac[1]:
        raise ConfigError("data.hands: release_reach_frac must start at or above grasp_reach_frac's high end "
                          f"({h.release_reach_frac} vs {h.grasp_reach_frac}): a hand is released further from the "
                          "shoulder than it was placed")
    _check_range(h.move_swing_frac, "data.hands.move_swing_frac", lo=0.2, hi=5.0)
    _check_share(h.ipsilateral_frac, "data.hands.ipsilateral_frac")
    _check_pos(h.move_max_s, "data.hands.move_max_s")
    for key in ("phase_offset_frac", "phase_jitter_s", "min_hold_s", "event_gap_s", "grasp_jitter_m", "table_inset_m", "lift_m",
                "contact_offset_m", "edge_margin_m", "swing_amplitude_rad", "elbow_flex_rad"):
        _check_pos(getattr(h, key), f"data.hands.{key}", allow_zero=True)
    p = cfg.posture
    _check_share(p.base_reach_frac, "data.posture.base_reach_frac", 0.3, 0.95)
    for key in ("max_pelvis_drop_m", "max_side_lean_rad", "max_extra_lean_rad", "ramp_m"):
        _check_pos(getattr(p, key), f"data.posture.{key}", allow_zero=True)
    b = cfg.body
    zero_ok = ("sway_gain", "yaw_gain_rad_per_m", "knee_flex_m", "min_knee_flex_rad", "toe_off_knee_flex_rad", "leg_reach_margin_m", "toe_off_skip",
               "heel_strike_skip", "toe_off_pitch_rad", "pelvis_smooth_s", "max_heel_rise_rad", "max_toe_rise_rad")
    for f in dataclasses.fields(BodyParams):
        _check_pos(getattr(b, f.name), f"data.body.{f.name}", allow_zero=f.name in zero_ok)
    for key in ("toe_off_skip", "heel_strike_skip"):
        if not 0.0 <= getattr(b, key) < 0.4:
            raise ConfigError(f"data.body.{key}: expected 0 <= x < 0.4, got {getattr(b, key)}")
    if not b.min_knee_flex_rad <= b.toe_off_knee_flex_rad < math.pi / 2:
        raise ConfigError(f"data.body: expected min_knee_flex_rad <= toe_off_knee_flex_rad < pi/2, got "
                          f"{b.min_knee_flex_rad} and {b.toe_off_knee_flex_rad} (a knee flexes more at toe-off than in stance)")
    if not 0.0 <= b.toe_off_pitch_rad <= b.max_heel_rise_rad:
        raise ConfigError(f"data.body.toe_off_pitch_rad: expected 0 <= x <= max_heel_rise_rad ({b.max_heel_rise_rad}), "
                          f"got {b.toe_off_pitch_rad} (the pelvis plan allows heel rises up to max_heel_rise_rad)")
    if not 0.5 <= b.subject_height_m <= 2.5:
        raise ConfigError(f"data.body.subject_height_m: {b.subject_height_m} m is not a human height (0.5..2.5 m)")


__all__ = [
    "BodyParams", "GAIT_CLASSES_DEFAULT", "GaitParams", "GeometryParams", "HAND_SUPPORT_KINDS", "HandParams",
    "PostureParams", "Range", "SyntheticConfig", "TASKS_DEFAULT", "TaskSpec",
]
