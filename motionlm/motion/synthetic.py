"""The synthetic supported-walking scene generator: the default corpus's motions.

The paper's 140 recordings (seven tasks x 20 trials, half in each direction) are not available
here, so this module generates their equivalent from continuous kinematics, deterministically
from a seed. The facts it is built on are in ``shared/docs/gait-facts.md``; where it departs from
them, the docstrings and ``docs/corpus.md`` say so.

What is generated, per trial (all vectorised over frames; loops run over steps and hand
placements, never over frames):

1. **A scene**: the floor, and per task a beam (along the whole walk), a handrail and/or a table
   beside the walkway over part of it. Surfaces are fixed in the world; a trial walks either
   along +x ("forward") or along -x ("reverse"), so a support that is on the left in one
   direction is on the right in the other (the paper's left/right symmetry).
2. **A footstep plan**: stand (feet side by side), a first step of the lead foot, strides
   alternating feet, a closing step that brings the feet side by side, stand. Step length,
   cadence, double-support share and step width are drawn per trial from the task's gait class
   (level, supported, beam, slow beam), with a small per-step jitter.
3. **Continuous kinematics**: swing feet follow minimum-jerk paths with a clearance arc; the
   pelvis progresses as the smoothed mid-point of the feet (so it passes over the stance foot),
   sways towards the stance foot, and is lowered wherever the legs could not reach the feet (the
   double-support dip that makes the CoM rise and fall). Free arms swing opposite to the legs.
4. **Hands on supports**, coordinated with the steps but not locked to them: a hand reaches
   ahead of its shoulder to a support in reach, holds while the body passes, is released once it
   falls behind the shoulder by the release limit and regrasps ahead; its moves are timed loosely
   on a leg's swing (random offset, duration and leg); after the support ends it returns to its
   free swing.
5. **A skeleton** (two-link IK for knees and elbows), **the CoM** from Winter's segment masses,
   and a few millimetres of temporally correlated measurement noise.

Output: :class:`~motionlm.motion.record.Motion` records exactly like the readers give (points LF,
RF, LH, RH, pelvis; com; R_world_body; surfaces with the floor; skeleton; meta), with
``contacts_truth`` from the generator's own contact schedule. Support poses and shape poses are
NOT generated: they emerge when the segmentation stage detects contacts on these trajectories.
There is no token- or support-level Markov chain anywhere in this module.

Entry points: :class:`SyntheticConfig` (every parameter; ``conf/data/synthetic.yaml`` mirrors the
defaults), :func:`generate_trial` (one Motion from an explicit rng), :func:`generate_motions`
(the whole corpus from a seed), :func:`trial_plan` (which task/direction/lead foot each trial gets),
:func:`trial_rngs` (a trial's generators: mirror pairs share their draws).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Iterator, Mapping

import numpy as np
from numpy.typing import NDArray

from motionlm.errors import ConfigError
from motionlm.motion.readers._common import winter_com
from motionlm.motion.record import Motion, Skeleton, Surface, floor

# --------------------------------------------------------------------------------------------
# Configuration
# --------------------------------------------------------------------------------------------

Range = tuple[float, float]


@dataclass(frozen=True, kw_only=True)
class GaitParams:
    """One gait class. Every ``*_m``/``*_frac`` pair is a (low, high) range drawn per trial."""

    cadence_steps_per_min: Range
    step_length_m: Range
    double_support_frac: Range  # total double support per gait cycle (two phases)
    step_width_m: Range  # lateral distance between the feet's lines
    swing_height_m: Range  # sole clearance at mid-swing
    trunk_lean_rad: Range  # forward lean of the trunk
    step_jitter_frac: float = 0.04  # per-step relative jitter of length and duration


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

    walk_length_m: Range = (3.5, 4.5)
    handrail_height_m: Range = (0.86, 0.97)  # top of the rail (building codes)
    handrail_radius_m: float = 0.02
    handrail_lateral_m: Range = (0.40, 0.48)  # rail axis from the walk line
    table_height_m: Range = (0.72, 0.76)
    table_near_edge_m: Range = (0.32, 0.38)  # near edge of the table top from the walk line
    table_depth_m: float = 0.6
    beam_height_m: float = 0.10
    beam_width_m: float = 0.10
    support_start_m: Range = (0.5, 1.1)  # a hand support begins this far after the walk start
    support_end_m: Range = (0.5, 1.1)  # and ends this far before the walk end


@dataclass(frozen=True, kw_only=True)
class HandParams:
    """How hands use supports and swing when free."""

    reach_forward_m: Range = (0.35, 0.55)  # a grasp is placed this far ahead of the shoulder
    release_behind_m: Range = (0.10, 0.30)  # released once the shoulder is this far past it
    transfer_swing_frac: Range = (0.45, 0.65)  # a hand move lasts this share of the leg's swing
    phase_offset_frac: float = 0.2  # a hand move starts this share of the swing after toe-off
    phase_jitter_s: float = 0.05  # std of a hand move's start around the toe-off it is timed on
    release_lead_frac: float = 0.3  # a release may come this many swings before the limit
    ipsilateral_frac: float = 0.4  # share of hand moves timed on the same-side leg (drawn per move)
    grasp_jitter_m: float = 0.015  # per-grasp lateral jitter of the hand on the support
    lift_m: float = 0.08  # arc height of a hand move
    contact_offset_m: float = 0.01  # hand-centre distance to the surface while holding
    edge_margin_m: float = 0.10  # grasps stay this far inside the support's ends
    swing_gain: float = 0.14  # free hand fore-aft offset per metre of foot separation
    table_lean_rad: float = 0.30  # extra trunk lean while a hand presses on a table


@dataclass(frozen=True, kw_only=True)
class BodyParams:
    """Anthropometrics (Winter, as the MMM model uses): lengths as fractions of body height."""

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
    shoulder_half_width_frac: float = 0.13
    trunk_frac: float = 0.288  # hip joints to shoulder joints
    head_frac: float = 0.10  # shoulder line to the head's centre
    toe_off_skip: float = 0.15  # the swing foot's min-jerk path starts this far in (speed at toe-off)
    heel_strike_skip: float = 0.08  # ... and ends this far before its end (speed at heel strike)
    lift_power: float = 0.6  # swing clearance arc sin(pi tau)^power (lower: quicker lift, firmer landing)
    knee_flex_m: float = 0.015  # the standing hip sits this much below full leg extension
    leg_reach_extra_m: float = 0.03  # heel rise / toe-off lengthen the leg in double support
    sway_gain: float = 0.55  # lateral pelvis shift towards the stance foot (fraction)
    yaw_gain_rad_per_m: float = 0.08  # pelvis yaw per metre of fore-aft foot separation


GAIT_CLASSES_DEFAULT: dict[str, GaitParams] = {
    "level": GaitParams(cadence_steps_per_min=(100.0, 120.0), step_length_m=(0.62, 0.75),
                        double_support_frac=(0.18, 0.24), step_width_m=(0.08, 0.14),
                        swing_height_m=(0.06, 0.09), trunk_lean_rad=(0.02, 0.06)),
    "supported": GaitParams(cadence_steps_per_min=(90.0, 110.0), step_length_m=(0.55, 0.68),
                            double_support_frac=(0.22, 0.30), step_width_m=(0.08, 0.14),
                            swing_height_m=(0.06, 0.09), trunk_lean_rad=(0.04, 0.08)),
    "beam": GaitParams(cadence_steps_per_min=(65.0, 85.0), step_length_m=(0.35, 0.48),
                       double_support_frac=(0.30, 0.42), step_width_m=(0.0, 0.04),
                       swing_height_m=(0.06, 0.09), trunk_lean_rad=(0.06, 0.12)),
    "beam_slow": GaitParams(cadence_steps_per_min=(50.0, 65.0), step_length_m=(0.30, 0.42),
                            double_support_frac=(0.36, 0.50), step_width_m=(0.0, 0.04),
                            swing_height_m=(0.06, 0.09), trunk_lean_rad=(0.08, 0.14)),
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
    mirror_pairs: bool = True  # odd trials replay the previous trial's draws, walked the other way
    frame_rate_hz: float = 100.0
    stand_start_s: Range = (0.6, 1.0)
    stand_end_s: Range = (0.6, 1.0)
    noise_std_m: float = 0.002
    noise_corr_s: float = 0.03
    tasks: Mapping[str, TaskSpec] = field(default_factory=lambda: dict(TASKS_DEFAULT))
    gaits: Mapping[str, GaitParams] = field(default_factory=lambda: dict(GAIT_CLASSES_DEFAULT))
    geometry: GeometryParams = field(default_factory=GeometryParams)
    hands: HandParams = field(default_factory=HandParams)
    body: BodyParams = field(default_factory=BodyParams)

    def __post_init__(self) -> None:
        _validate(self)

    # ---- from a plain mapping (a resolved Hydra config) --------------------------------------
    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "SyntheticConfig":
        """Build from a plain mapping (e.g. ``OmegaConf.to_container(cfg.data)``).

        Unknown keys raise ConfigError naming the key; keys absent keep their defaults. The keys
        ``source`` and ``name`` (Hydra bookkeeping) are ignored.
        """
        d = dict(d)
        d.pop("source", None)
        d.pop("name", None)
        kw: dict[str, Any] = {}
        top = {f.name: f for f in dataclasses.fields(cls)}
        named = {"tasks": TaskSpec, "gaits": GaitParams}  # name -> one of these
        nested = {"geometry": GeometryParams, "hands": HandParams, "body": BodyParams}
        for key, value in d.items():
            if key not in top:
                raise ConfigError(f"data: unknown synthetic-generator key {key!r}; known keys: {sorted(top)}")
            if key in named:
                kw[key] = {str(n): _build(named[key], v, f"data.{key}.{n}") for n, v in _mapping(value, f"data.{key}").items()}
            elif key in nested:
                kw[key] = _build(nested[key], value, f"data.{key}")
            else:
                kw[key] = _coerce(value, top[key].type, f"data.{key}")
        return cls(**kw)

    def to_dict(self) -> dict[str, Any]:
        return _plain(dataclasses.asdict(self))


def _plain(x: Any) -> Any:
    if isinstance(x, Mapping):
        return {str(k): _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    return x


def _mapping(value: Any, where: str) -> Mapping:
    if not isinstance(value, Mapping):
        raise ConfigError(f"{where}: expected a mapping, got {type(value).__name__} {value!r}")
    return value


def _coerce(value: Any, annotation: Any, where: str) -> Any:
    ann = str(annotation)
    if ann in ("Range", "tuple[float, float]"):
        if not isinstance(value, (list, tuple)) or len(value) != 2:
            raise ConfigError(f"{where}: expected a [low, high] pair of numbers, got {value!r}")
        try:
            return (float(value[0]), float(value[1]))
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"{where}: expected a [low, high] pair of numbers, got {value!r}") from exc
    if ann == "tuple[str, ...]":
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{where}: expected a list of names, got {value!r}")
        return tuple(str(v) for v in value)
    if ann == "bool":
        if not isinstance(value, bool):
            raise ConfigError(f"{where}: expected true or false, got {value!r}")
        return value
    if ann == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where}: expected an integer, got {value!r}")
        return value
    if ann == "float":
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{where}: expected a number, got {value!r}")
        return float(value)
    if ann == "str":
        if not isinstance(value, str):
            raise ConfigError(f"{where}: expected a string, got {value!r}")
        return value
    return value


def _build(cls: type, value: Any, where: str) -> Any:
    value = _mapping(value, where)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    kw = {}
    for key, v in value.items():
        if key not in fields:
            raise ConfigError(f"{where}: unknown key {key!r}; known keys: {sorted(fields)}")
        kw[key] = _coerce(v, fields[key].type, f"{where}.{key}")
    try:
        return cls(**kw)
    except TypeError as exc:
        missing = sorted(set(n for n, f in fields.items()
                             if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING) - set(kw))
        raise ConfigError(f"{where}: missing key(s) {missing}") from exc


def _check_range(r: Range, where: str, *, lo: float = -math.inf, hi: float = math.inf) -> None:
    a, b = r
    if not (math.isfinite(a) and math.isfinite(b)) or a > b:
        raise ConfigError(f"{where}: expected low <= high (finite), got [{a}, {b}]")
    if a < lo or b > hi:
        raise ConfigError(f"{where}: [{a}, {b}] must lie within [{lo}, {hi}]")


def _check_pos(x: float, where: str, *, allow_zero: bool = False) -> None:
    if not math.isfinite(x) or x < 0 or (x == 0 and not allow_zero):
        raise ConfigError(f"{where}: expected a {'non-negative' if allow_zero else 'positive'} number, got {x}")


def _validate(cfg: SyntheticConfig) -> None:
    if isinstance(cfg.trials_per_task, bool) or not isinstance(cfg.trials_per_task, int) or cfg.trials_per_task < 1:
        raise ConfigError(f"data.trials_per_task: expected an integer >= 1, got {cfg.trials_per_task!r}")
    _check_pos(cfg.frame_rate_hz, "data.frame_rate_hz")
    if cfg.frame_rate_hz < 20:
        raise ConfigError(f"data.frame_rate_hz: {cfg.frame_rate_hz} Hz is too coarse for gait; use >= 20 (the paper: 100)")
    _check_range(cfg.stand_start_s, "data.stand_start_s", lo=0.1)
    _check_range(cfg.stand_end_s, "data.stand_end_s", lo=0.1)
    _check_pos(cfg.noise_std_m, "data.noise_std_m", allow_zero=True)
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
    _check_range(geo.support_start_m, "data.geometry.support_start_m", lo=0.0)
    _check_range(geo.support_end_m, "data.geometry.support_end_m", lo=0.0)
    for key in ("handrail_radius_m", "table_depth_m", "beam_height_m", "beam_width_m"):
        _check_pos(getattr(geo, key), f"data.geometry.{key}")
    if geo.support_start_m[1] + geo.support_end_m[1] + 0.5 > geo.walk_length_m[0]:
        raise ConfigError("data.geometry: support_start_m + support_end_m leave less than 0.5 m of support on the "
                          f"shortest walk ({geo.walk_length_m[0]} m); shorten them or lengthen walk_length_m")
    h = cfg.hands
    _check_range(h.reach_forward_m, "data.hands.reach_forward_m", lo=0.0, hi=0.8)
    _check_range(h.release_behind_m, "data.hands.release_behind_m", lo=-0.2, hi=0.8)
    _check_range(h.transfer_swing_frac, "data.hands.transfer_swing_frac", lo=0.2, hi=5.0)
    if h.reach_forward_m[0] + h.release_behind_m[0] <= 0.05:
        raise ConfigError("data.hands: reach_forward_m + release_behind_m must exceed 0.05 m, or a grasp is "
                          "released as soon as it is placed")
    if not 0.0 <= h.ipsilateral_frac <= 1.0:
        raise ConfigError(f"data.hands.ipsilateral_frac: expected a share in [0, 1], got {h.ipsilateral_frac}")
    for key in ("phase_offset_frac", "release_lead_frac", "phase_jitter_s", "grasp_jitter_m", "lift_m", "contact_offset_m", "edge_margin_m", "swing_gain", "table_lean_rad"):
        _check_pos(getattr(h, key), f"data.hands.{key}", allow_zero=True)
    b = cfg.body
    for f in dataclasses.fields(BodyParams):
        if f.name in ("sway_gain", "yaw_gain_rad_per_m", "knee_flex_m", "leg_reach_extra_m", "toe_off_skip",
                      "heel_strike_skip"):
            _check_pos(getattr(b, f.name), f"data.body.{f.name}", allow_zero=True)
        else:
            _check_pos(getattr(b, f.name), f"data.body.{f.name}")
    for key in ("toe_off_skip", "heel_strike_skip"):
        if not 0.0 <= getattr(b, key) < 0.4:
            raise ConfigError(f"data.body.{key}: expected 0 <= x < 0.4, got {getattr(b, key)}")
    if not 0.5 <= b.subject_height_m <= 2.5:
        raise ConfigError(f"data.body.subject_height_m: {b.subject_height_m} m is not a human height (0.5..2.5 m)")


# --------------------------------------------------------------------------------------------
# Trial plan (which task, direction and lead foot each trial gets)
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class TrialSpec:
    """Task, trial index, direction (+1 forward along world x, -1 reverse), lead foot, and the
    trial whose draws this one mirrors (None for an independent trial)."""

    task: str
    task_index: int
    trial: int
    direction: int
    lead_foot: str
    mirror_of: int | None = None


def trial_plan(cfg: SyntheticConfig) -> list[TrialSpec]:
    """All trials in corpus order: per task, trials 0..n-1.

    Even trials walk forward, odd ones reverse. The lead foot of the forward trials alternates in
    pairs (LF, RF, LF, ...) by trial // 2; a reverse trial leads with the other foot than the
    forward trial before it, so with ``mirror_pairs`` trial 2j+1 is the mirror image of trial 2j
    (same draws, walked the other way past the same kind of scene). A task with a multiple of four
    trials is exactly balanced in direction and lead foot.
    """
    out = []
    for ti, task in enumerate(cfg.tasks):
        for k in range(cfg.trials_per_task):
            fwd_lead = "LF" if (k // 2) % 2 == 0 else "RF"
            if k % 2 == 0:
                out.append(TrialSpec(task=task, task_index=ti, trial=k, direction=1, lead_foot=fwd_lead))
            else:
                out.append(TrialSpec(task=task, task_index=ti, trial=k, direction=-1,
                                     lead_foot="RF" if fwd_lead == "LF" else "LF",
                                     mirror_of=k - 1 if cfg.mirror_pairs else None))
    return out


def trial_rngs(seed: int, spec: TrialSpec) -> tuple[np.random.Generator, np.random.Generator]:
    """(draws, noise) generators of one trial, independent of the other trials and of
    trials_per_task. A mirrored trial shares its partner's draw stream; its noise is its own."""
    key = spec.trial if spec.mirror_of is None else spec.mirror_of
    draws = np.random.default_rng(np.random.SeedSequence([int(seed), spec.task_index, key, 0]))
    noise = np.random.default_rng(np.random.SeedSequence([int(seed), spec.task_index, spec.trial, 1]))
    return draws, noise


def generate_motions(cfg: SyntheticConfig | None = None, *, seed: int = 0) -> Iterator[Motion]:
    """Every trial of the corpus, in :func:`trial_plan` order, deterministic from ``seed``."""
    cfg = cfg or SyntheticConfig()
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ConfigError(f"seed: expected a non-negative integer, got {seed!r}")
    for spec in trial_plan(cfg):
        draws, noise = trial_rngs(int(seed), spec)
        yield generate_trial(cfg, spec, rng=draws, noise_rng=noise, seed=int(seed))


# --------------------------------------------------------------------------------------------
# Kinematic helpers
# --------------------------------------------------------------------------------------------


def _minjerk(tau: NDArray) -> NDArray:
    tau = np.clip(tau, 0.0, 1.0)
    return tau ** 3 * (10.0 - 15.0 * tau + 6.0 * tau ** 2)


def _swing_profile(tau: NDArray, skip_start: float, skip_end: float) -> NDArray:
    """Forward progress 0..1 of a swing foot: the part [skip_start, 1 - skip_end] of a
    minimum-jerk curve, so the foot leaves the ground already moving (toe-off) and still moves a
    little at heel strike."""
    a, b = float(skip_start), 1.0 - float(skip_end)
    m0, m1 = float(_minjerk(np.array(a))), float(_minjerk(np.array(b)))
    return (_minjerk(a + (b - a) * np.clip(tau, 0.0, 1.0)) - m0) / (m1 - m0)


def _lift_profile(tau: NDArray, power: float) -> NDArray:
    """Height 0..1..0 of a swing foot: sin(pi tau)^power (power < 1: quick lift, firm landing)."""
    return np.sin(np.pi * np.clip(tau, 0.0, 1.0)) ** power


def _u(rng: np.random.Generator, r: Range) -> float:
    return float(rng.uniform(r[0], r[1])) if r[1] > r[0] else float(r[0])


def _smooth(x: NDArray, width: int) -> NDArray:
    """Moving average with a Hann window of ``width`` samples along axis 0, edges held."""
    if width < 3:
        return x
    w = np.hanning(width + 2)[1:-1]
    w /= w.sum()
    pad = width // 2
    if x.ndim == 1:
        xp = np.concatenate([np.full(pad, x[0]), x, np.full(width - pad - 1, x[-1])])
        return np.convolve(xp, w, mode="valid")
    return np.stack([_smooth(x[:, j], width) for j in range(x.shape[1])], axis=1)


def _correlated_noise(rng: np.random.Generator, n: int, std_m: float, corr_samples: float) -> NDArray:
    """(n, 3) Gaussian noise of std ``std_m``, low-passed over ``corr_samples`` (marker jitter)."""
    white = rng.standard_normal((n, 3))
    if std_m == 0:
        return np.zeros((n, 3))
    if corr_samples >= 1:
        half = int(math.ceil(3 * corr_samples))
        k = np.exp(-0.5 * (np.arange(-half, half + 1) / corr_samples) ** 2)
        k /= math.sqrt(float((k ** 2).sum()))  # unit variance after filtering
        white = np.stack([np.convolve(white[:, j], k, mode="same") for j in range(3)], axis=1)
    return std_m * white


def two_link_ik(root: NDArray, target: NDArray, l1: float, l2: float, hint: NDArray) -> NDArray:
    """Middle joint (knee, elbow) of a two-link chain from ``root`` to ``target``.

    root, target: (T, 3); hint: (T, 3) or (3,), the direction the joint bends towards. Where the
    target is out of reach the chain is drawn straight towards it. Returns (T, 3).
    """
    d_vec = target - root
    d = np.linalg.norm(d_vec, axis=-1, keepdims=True)
    e = d_vec / np.maximum(d, 1e-9)
    dc = np.clip(d, abs(l1 - l2) + 1e-6, l1 + l2 - 1e-6)
    a = (l1 ** 2 - l2 ** 2 + dc ** 2) / (2 * dc)
    h = np.sqrt(np.maximum(l1 ** 2 - a ** 2, 0.0))
    hint = np.broadcast_to(hint, d_vec.shape)
    n = hint - np.sum(hint * e, axis=-1, keepdims=True) * e
    n = n / np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), 1e-9)
    return root + a * e + h * n


#: Skeleton joints and parents (drawn by motionlm.viz.skeleton).
SKELETON_NAMES: tuple[str, ...] = (
    "pelvis", "hip_L", "knee_L", "ankle_L", "toe_L", "hip_R", "knee_R", "ankle_R", "toe_R",
    "neck", "head", "shoulder_L", "elbow_L", "wrist_L", "hand_L", "shoulder_R", "elbow_R", "wrist_R", "hand_R",
)
SKELETON_PARENTS: tuple[int, ...] = (-1, 0, 1, 2, 3, 0, 5, 6, 7, 0, 9, 9, 11, 12, 13, 9, 15, 16, 17)

#: The skeleton's segments as (Winter segment kind, proximal joint, distal joint); masses and CoM
#: positions are ``motionlm.motion.readers._common.WINTER_SEGMENTS``.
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


def com_from_skeleton(p_world_m: NDArray) -> NDArray:
    """Whole-body CoM (T, 3) from skeleton joints (T, J, 3) in SKELETON_NAMES order."""
    idx = {n: i for i, n in enumerate(SKELETON_NAMES)}
    return winter_com([(kind, p_world_m[:, idx[prox]], p_world_m[:, idx[dist]]) for kind, prox, dist in SEGMENT_MASS_MODEL])


# --------------------------------------------------------------------------------------------
# One trial
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class _HandSupport:
    kind: str
    u_start_m: float  # support span along the walk (path frame)
    u_end_m: float
    v_m: float  # lateral position of the hand while holding (path frame, left +)
    z_m: float  # height of the hand centre while holding


def _scene(cfg: SyntheticConfig, task: TaskSpec, rng: np.random.Generator, walk_m: float, dirn: int):
    """Surfaces in the world frame (the walkway runs from x=0 to x=walk_m along y=0; a forward
    trial starts at x=0, a reverse one at x=walk_m) and, per world side (+1: y > 0, -1: y < 0),
    the hand support there: (kind, x0, x1, lateral |y|, hand height).

    The support's margins are drawn from the walker's start and end, so a reverse trial that
    replays a forward trial's draws sees the same scene mirrored."""
    geo, hands = cfg.geometry, cfg.hands
    surfaces = [floor(0.0)]
    ground_z = 0.0
    if task.beam:
        ground_z = geo.beam_height_m
        length = walk_m + 1.0
        surfaces.append(Surface(name="beam", kind="beam", shape="box",
                                center_m=(walk_m / 2, 0.0, geo.beam_height_m),
                                half_extent_m=(length / 2, geo.beam_width_m / 2)))
    sides: dict[int, tuple] = {}
    for side, kind in zip((1, -1), task.supports):
        from_start = _u(rng, geo.support_start_m)
        before_end = _u(rng, geo.support_end_m)
        x0, x1 = (from_start, walk_m - before_end) if dirn > 0 else (before_end, walk_m - from_start)
        if kind == "handrail":
            top = _u(rng, geo.handrail_height_m)
            lat = _u(rng, geo.handrail_lateral_m)
            r = geo.handrail_radius_m
            zc = top - r
            surfaces.append(Surface(name=f"handrail_{'left' if side > 0 else 'right'}", kind="handrail",
                                    shape="segment", p0_m=(x0, side * lat, zc), p1_m=(x1, side * lat, zc), radius_m=r))
            sides[side] = ("handrail", x0, x1, lat, top + hands.contact_offset_m)
        else:
            top = _u(rng, geo.table_height_m)
            edge = _u(rng, geo.table_near_edge_m)
            depth = geo.table_depth_m
            surfaces.append(Surface(name=f"table_{'left' if side > 0 else 'right'}", kind="table", shape="box",
                                    center_m=((x0 + x1) / 2, side * (edge + depth / 2), top),
                                    half_extent_m=((x1 - x0) / 2, depth / 2)))
            sides[side] = ("table", x0, x1, edge + 0.07, top + hands.contact_offset_m)
    return tuple(surfaces), ground_z, sides


def generate_trial(cfg: SyntheticConfig, spec: TrialSpec, *, rng: np.random.Generator,
                   noise_rng: np.random.Generator | None = None, seed: int | None = None) -> Motion:
    """One synthetic recording.

    cfg: the generator's parameters; spec: task, trial, direction, lead foot (see trial_plan);
    rng: the generator of the trial's scene, gait and hand draws; noise_rng: the generator of its
    measurement noise (default: ``rng``, after every other draw). The same rng state with the
    direction reversed and the lead foot swapped gives the mirror image of the walk. Returns a
    Motion whose ``contacts_truth`` is the generator's own contact schedule.
    """
    if spec.task not in cfg.tasks:
        raise ConfigError(f"task {spec.task!r} is not configured; known tasks: {list(cfg.tasks)}")
    if spec.direction not in (1, -1) or spec.lead_foot not in ("LF", "RF"):
        raise ConfigError(f"trial spec: direction must be +1/-1 and lead_foot LF/RF, got {spec.direction}, {spec.lead_foot}")
    task = cfg.tasks[spec.task]
    gait = cfg.gaits[task.gait]
    body = cfg.body
    H = body.subject_height_m
    fps = cfg.frame_rate_hz
    dirn = spec.direction

    # ---- per-trial draws (fixed order: keeps a trial's output stable) ----------------------
    walk_m = _u(rng, cfg.geometry.walk_length_m)
    surfaces, ground_z, world_sides = _scene(cfg, task, rng, walk_m, dirn)
    cadence = _u(rng, gait.cadence_steps_per_min)
    step_nominal_m = _u(rng, gait.step_length_m)
    ds_frac = _u(rng, gait.double_support_frac)
    width_m = _u(rng, gait.step_width_m)
    swing_h = _u(rng, gait.swing_height_m)
    lean0 = _u(rng, gait.trunk_lean_rad)
    t_stand0 = _u(rng, cfg.stand_start_s)
    t_stand1 = _u(rng, cfg.stand_end_s)

    # ---- footstep plan (path frame: u along the walk, v to the walker's left) --------------
    n_steps = max(2, int(round(walk_m / step_nominal_m)))
    step_m = walk_m / n_steps
    jit = gait.step_jitter_frac
    # landing positions: lead foot to 1 step, then alternate by strides, last foot lands at walk_m
    land_u = np.arange(1, n_steps + 1) * step_m
    land_u[:-1] += step_m * jit * rng.standard_normal(n_steps - 1)
    land_u = np.maximum.accumulate(land_u)
    land_u = np.append(land_u, walk_m)  # the closing step: the trailing foot beside the leader
    feet_order = [spec.lead_foot if k % 2 == 0 else ("RF" if spec.lead_foot == "LF" else "LF")
                  for k in range(len(land_u))]
    step_period_s = 60.0 / cadence * (1.0 + jit * rng.standard_normal(len(land_u)))
    t_swing = (1.0 - ds_frac) * step_period_s
    t_ds = ds_frac * step_period_s
    lat = {"LF": width_m / 2, "RF": -width_m / 2}

    liftoff_s = t_stand0 + np.concatenate([[0.0], np.cumsum(step_period_s)[:-1]])
    landing_s = liftoff_s + t_swing
    t_end = landing_s[-1] + t_ds[-1] + t_stand1
    n = int(math.floor(t_end * fps)) + 1
    times_s = np.arange(n) / fps

    foot = {f: np.zeros((n, 3)) for f in ("LF", "RF")}
    stance = {f: np.ones(n, dtype=bool) for f in ("LF", "RF")}
    for f in foot:
        foot[f][:, 1] = lat[f]
        foot[f][:, 2] = ground_z
    prev_u = {"LF": 0.0, "RF": 0.0}
    for k, f in enumerate(feet_order):
        i0 = int(math.ceil(liftoff_s[k] * fps))
        i1 = int(math.ceil(landing_s[k] * fps))
        tau = (times_s[i0:i1] - liftoff_s[k]) / t_swing[k]
        s = _swing_profile(tau, body.toe_off_skip, body.heel_strike_skip)
        u0, u1 = prev_u[f], float(land_u[k])
        foot[f][i0:i1, 0] = u0 + (u1 - u0) * s
        foot[f][i1:, 0] = u1
        # clearance arc: a quick lift at toe-off (the heel is already up), a gentle heel strike
        foot[f][i0:i1, 2] = ground_z + swing_h * _lift_profile(tau, body.lift_power)
        stance[f][i0:i1] = False
        prev_u[f] = u1

    # ---- pelvis: progression, sway, height ------------------------------------------------
    win = max(3, int(round(float(np.mean(step_period_s)) * fps)))
    pelvis = np.zeros((n, 3))
    pelvis[:, 0] = _smooth(0.5 * (foot["LF"][:, 0] + foot["RF"][:, 0]), win)
    single_l = stance["LF"] & ~stance["RF"]
    single_r = stance["RF"] & ~stance["LF"]
    sway_target = np.where(single_l, foot["LF"][:, 1], np.where(single_r, foot["RF"][:, 1], 0.5 * (foot["LF"][:, 1] + foot["RF"][:, 1])))
    pelvis[:, 1] = body.sway_gain * _smooth(sway_target, win)
    leg_m = (body.thigh_frac + body.shank_frac) * H
    ankle_m = body.ankle_frac * H
    hip_nominal = ground_z + ankle_m + leg_m - body.knee_flex_m
    reach = leg_m + body.leg_reach_extra_m
    hip_half = body.hip_half_width_frac * H
    z_cap = np.full(n, hip_nominal)
    for f, side in (("LF", 1.0), ("RF", -1.0)):
        dx = pelvis[:, 0] - foot[f][:, 0]
        dy = pelvis[:, 1] + side * hip_half - foot[f][:, 1]
        horiz2 = np.minimum(dx ** 2 + dy ** 2, (0.98 * reach) ** 2)
        # only a foot on its support constrains the hip (a swing foot is lifted by the knee)
        cap = foot[f][:, 2] + ankle_m + np.sqrt(reach ** 2 - horiz2)
        z_cap = np.where(stance[f], np.minimum(z_cap, cap), z_cap)
    pelvis[:, 2] = _smooth(z_cap, max(3, int(round(0.12 * fps))))

    # body heading in the path frame: a small pelvis yaw with the legs
    yaw = -body.yaw_gain_rad_per_m * (foot["LF"][:, 0] - foot["RF"][:, 0])
    fwd = np.stack([np.cos(yaw), np.sin(yaw), np.zeros(n)], axis=1)
    left = np.stack([-np.sin(yaw), np.cos(yaw), np.zeros(n)], axis=1)
    up = np.array([0.0, 0.0, 1.0])

    # ---- hands -------------------------------------------------------------------------------
    trunk_m = body.trunk_frac * H
    sh_half = body.shoulder_half_width_frac * H
    arm_l1 = body.upper_arm_frac * H
    arm_l2 = (body.forearm_frac + body.hand_frac) * H
    shoulder_u_plan = pelvis[:, 0] + trunk_m * math.sin(lean0)
    hand_hang_z = pelvis[:, 2] + trunk_m * math.cos(lean0) - 0.97 * (arm_l1 + arm_l2)
    hands_pos: dict[str, NDArray] = {}
    hands_hold: dict[str, NDArray] = {}
    table_hold = np.zeros(n)
    hand_order = (("LH", 1.0, "LF", "RF"), ("RH", -1.0, "RF", "LF"))
    # the hand on the world's +y side first, so a mirrored trial spends its draws on the mirrored hand
    for limb, side, ipsi, contra in (hand_order if dirn > 0 else hand_order[::-1]):
        free = np.zeros((n, 3))
        offset = cfg.hands.swing_gain * (foot[contra][:, 0] - foot[ipsi][:, 0])
        free[:, 0] = shoulder_u_plan - 0.03 + offset
        free[:, 1] = pelvis[:, 1] + side * (sh_half + 0.02)
        free[:, 2] = hand_hang_z + 0.25 * offset ** 2 / max(arm_l1 + arm_l2, 1e-6)
        # the support on this hand's side, in the path frame
        sup = None
        world_side = int(side * dirn)  # walking reverse turns the walker's left to world -y
        if world_side in world_sides:
            kind, x0, x1, lat_abs, zc = world_sides[world_side]
            ua, ub = sorted((dirn * (x0 - (0.0 if dirn > 0 else walk_m)), dirn * (x1 - (0.0 if dirn > 0 else walk_m))))
            sup = _HandSupport(kind=kind, u_start_m=ua, u_end_m=ub, v_m=side * lat_abs, z_m=zc)
        swings = {leg: [(liftoff_s[k], t_swing[k]) for k, f in enumerate(feet_order) if f == leg] for leg in (ipsi, contra)}
        pos, hold = _plan_hand(times_s, shoulder_u_plan, free, sup, cfg, rng, side, swings[contra], swings[ipsi])
        hands_pos[limb] = pos
        hands_hold[limb] = hold
        if sup is not None and sup.kind == "table":
            table_hold = np.maximum(table_hold, hold.astype(float))

    # ---- measurement noise on the tracked points -------------------------------------------
    corr = cfg.noise_corr_s * fps
    points_path = {"LF": foot["LF"], "RF": foot["RF"], "LH": hands_pos["LH"], "RH": hands_pos["RH"], "pelvis": pelvis}
    nrng = rng if noise_rng is None else noise_rng
    noisy = {name: p + _correlated_noise(nrng, n, cfg.noise_std_m, corr) for name, p in points_path.items()}

    # ---- skeleton (path frame) ---------------------------------------------------------------
    lean = lean0 + cfg.hands.table_lean_rad * _smooth(table_hold, max(3, int(round(0.3 * fps))))
    p = noisy["pelvis"]
    trunk_dir = np.cos(lean)[:, None] * up + np.sin(lean)[:, None] * fwd
    neck = p + trunk_m * trunk_dir
    head = neck + body.head_frac * H * trunk_dir
    joints: dict[str, NDArray] = {"pelvis": p, "neck": neck, "head": head}
    for f, side, suffix in (("LF", 1.0, "L"), ("RF", -1.0, "R")):
        sole = noisy[f]
        hip = p + side * hip_half * left
        ankle = sole + ankle_m * up - 0.25 * body.foot_frac * H * fwd
        toe = sole + 0.6 * body.foot_frac * H * fwd
        knee = two_link_ik(hip, ankle, body.thigh_frac * H, body.shank_frac * H, fwd)
        joints.update({f"hip_{suffix}": hip, f"knee_{suffix}": knee, f"ankle_{suffix}": ankle, f"toe_{suffix}": toe})
    for h, side, suffix in (("LH", 1.0, "L"), ("RH", -1.0, "R")):
        shoulder = neck + side * sh_half * left
        hand = noisy[h]
        elbow = two_link_ik(shoulder, hand, arm_l1, arm_l2, -fwd + 0.5 * side * left)
        wrist = elbow + (hand - elbow) * (body.forearm_frac * H / arm_l2)
        joints.update({f"shoulder_{suffix}": shoulder, f"elbow_{suffix}": elbow, f"wrist_{suffix}": wrist, f"hand_{suffix}": hand})
    skel_path = np.stack([joints[name] for name in SKELETON_NAMES], axis=1)  # (T, J, 3)

    # ---- path frame -> world --------------------------------------------------------------------
    x_start = 0.0 if dirn > 0 else walk_m

    def to_world(a: NDArray) -> NDArray:
        out = np.array(a, dtype=np.float64, copy=True)
        out[..., 0] = x_start + dirn * a[..., 0]
        out[..., 1] = dirn * a[..., 1]
        return out

    skel_world = to_world(skel_path)
    com = com_from_skeleton(skel_world)
    heading = yaw + (0.0 if dirn > 0 else math.pi)
    c, s_ = np.cos(heading), np.sin(heading)
    R = np.zeros((n, 3, 3))
    R[:, 0, 0], R[:, 1, 0] = c, s_
    R[:, 0, 1], R[:, 1, 1] = -s_, c
    R[:, 2, 2] = 1.0
    points_world = {name: to_world(a) for name, a in noisy.items()}
    truth = {"LF": stance["LF"], "RF": stance["RF"], "LH": hands_hold["LH"], "RH": hands_hold["RH"]}
    meta = {
        "source": f"synthetic/{spec.task}/{spec.trial:02d}",
        "generator": "motionlm.motion.synthetic",
        "task": spec.task,
        "trial": spec.trial,
        "direction": "forward" if dirn > 0 else "reverse",
        "lead_foot": spec.lead_foot,
        "mirror_of": spec.mirror_of,
        "seed": seed,
        "subject_height_m": H,
        "subject_mass_kg": body.subject_mass_kg,
        "frame_rate_hz": fps,
        "walk_length_m": round(walk_m, 6),
        "cadence_steps_per_min": round(cadence, 6),
        "step_length_m": round(step_m, 6),
        "double_support_frac": round(ds_frac, 6),
        "beam": task.beam,
        "supports": list(task.supports),
    }
    return Motion(times_s=times_s, points_world_m=points_world, com_world_m=com, R_world_body=R,
                  surfaces=surfaces, skeleton=Skeleton(names=SKELETON_NAMES, parents=SKELETON_PARENTS, p_world_m=skel_world),
                  contacts_truth=truth, meta=meta)


#: How far a grasping hand centre may sit beside a handrail's axis (the grasp jitter is clipped to it).
RAIL_GRIP_LATERAL_M = 0.01


def _plan_hand(times_s: NDArray, shoulder_u: NDArray, free: NDArray, sup: _HandSupport | None,
               cfg: SyntheticConfig, rng: np.random.Generator, side: float,
               contra_swings: list[tuple[float, float]],
               ipsi_swings: list[tuple[float, float]]) -> tuple[NDArray, NDArray]:
    """Hand path (T, 3) in the path frame and its holding track (T,) bool.

    Coordination with the legs (not a lock): like an arm swing, a hand mostly moves forward while
    the contralateral leg swings; a share ``ipsilateral_frac`` of the moves (drawn per move) is timed
    on the same-side leg instead. A move starts ``phase_offset_frac`` of a swing after that leg's
    toe-off (plus a random ``phase_jitter_s``) and lasts ``transfer_swing_frac`` of the
    swing, so the hand usually lands before the heel strikes. The first grasp is the
    first move whose landing point lies inside the support; a grasp is released at the first toe-off
    of that leg once the shoulder has (nearly: ``release_lead_frac`` swings early) passed it by
    ``release_behind_m``; the next grasp lands ``reach_forward_m`` ahead of the shoulder, or, past
    the support's end, the hand returns to its free swing. Loops over hand moves (a handful per
    trial), filling frame ranges with vector operations.
    """
    n = times_s.shape[0]
    pos = free.copy()
    hold = np.zeros(n, dtype=bool)
    if sup is None or not contra_swings or not ipsi_swings:
        return pos, hold
    hp = cfg.hands
    fps = 1.0 / (times_s[1] - times_s[0])
    lo, hi = sup.u_start_m + hp.edge_margin_m, sup.u_end_m - hp.edge_margin_m
    legs = {name: (np.array([int(round(t * fps)) for t, _ in sw]), np.array([max(2, int(round(d * fps))) for _, d in sw]))
            for name, sw in (("contra", contra_swings), ("ipsi", ipsi_swings))}

    def pick_leg() -> tuple[NDArray, NDArray]:
        return legs["ipsi" if rng.random() < hp.ipsilateral_frac else "contra"]

    def move_plan(k: int) -> tuple[int, int]:
        """Start frame and length of a move timed on the k-th swing of the current leg."""
        i0 = int(lift_idx[k] + round(hp.phase_offset_frac * swing_n[k] + hp.phase_jitter_s * fps * rng.standard_normal()))
        n_tr = max(2, int(round(swing_n[k] * _u(rng, hp.transfer_swing_frac))))
        return max(i0, 0), n_tr

    lift_idx, swing_n = pick_leg()

    def grasp_point(i_land: int, ahead: float) -> NDArray:
        lateral = hp.grasp_jitter_m * rng.standard_normal()
        if sup.kind == "handrail":  # a hand wraps the rail: its centre cannot stray beside it
            lateral = float(np.clip(lateral, -RAIL_GRIP_LATERAL_M, RAIL_GRIP_LATERAL_M))
        return np.array([shoulder_u[min(i_land, n - 1)] + ahead, sup.v_m + side * lateral, sup.z_m])

    def move(i0: int, n_tr: int, start: NDArray | None, end: NDArray | None) -> int:
        """Fill frames i0..i0+n_tr with a minimum-jerk move; None means "the free swing"."""
        i1 = min(i0 + n_tr, n)
        if i1 <= i0:
            return i0
        tau = (np.arange(i0, i1) - i0) / max(n_tr, 1)
        sm = _minjerk(tau)[:, None]
        a = free[i0:i1] if start is None else start[None, :]
        b = free[i0:i1] if end is None else end[None, :]
        seg = (1 - sm) * a + sm * b
        seg[:, 2] += hp.lift_m * np.sin(np.pi * tau)
        pos[i0:i1] = seg
        return i1

    # first reach: the earliest move whose grasp lands inside the support
    g = None
    for k in range(len(lift_idx)):
        i0, n_tr = move_plan(k)
        ahead = _u(rng, hp.reach_forward_m)
        land_u = shoulder_u[min(i0 + n_tr, n - 1)] + ahead
        if land_u >= lo:
            if land_u <= hi:
                g = grasp_point(i0 + n_tr, ahead)
            break
    if g is None:
        return pos, hold
    i = move(i0, n_tr, None, g)
    while i < n:
        behind = _u(rng, hp.release_behind_m)
        past = np.nonzero(shoulder_u[i:] >= g[0] + behind)[0]
        if past.size == 0:
            hold[i:] = True
            pos[i:] = g
            break
        i_lim = i + int(past[0])
        lift_idx, swing_n = pick_leg()
        # the first toe-off once the hand is (nearly) at its release limit
        lead = int(round(hp.release_lead_frac * float(np.median(swing_n))))
        later = np.nonzero((lift_idx > i + 1) & (lift_idx >= i_lim - lead))[0]
        k = int(later[0]) if later.size else None
        if k is None:
            i_rel, n_tr = i_lim, max(2, int(round(float(np.median(swing_n)))))
        else:
            i_rel, n_tr = move_plan(k)
            i_rel = max(i_rel, i + 1)
        i_rel = min(i_rel, n)
        pos[i:i_rel] = g
        hold[i:i_rel] = True
        if i_rel >= n:
            break
        ahead = _u(rng, hp.reach_forward_m)
        g_next_u = shoulder_u[min(i_rel + n_tr, n - 1)] + ahead
        if g_next_u > hi or k is None:
            move(i_rel, n_tr, g, None)  # support ends: back to the free swing
            break
        g_prev = g
        g = grasp_point(i_rel + n_tr, ahead)
        i = move(i_rel, n_tr, g_prev, g)
    return pos, hold


__all__ = [
    "BodyParams", "GaitParams", "GeometryParams", "HandParams", "SyntheticConfig", "TaskSpec", "TrialSpec",
    "SKELETON_NAMES", "SKELETON_PARENTS", "com_from_skeleton", "generate_motions", "generate_trial",
    "trial_plan", "trial_rngs", "two_link_ik",
]
