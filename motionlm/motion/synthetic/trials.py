"""Trial assembly: which trials the corpus has, their random streams, and one trial end to end.

A trial: scene -> footsteps -> CoM plan -> posture -> pelvis (solved so that the skeleton's CoM
follows the plan) -> hand holds on the final shoulder path (a free hand kept beside a table) -> measurement noise on the IK
targets -> the skeleton (fixed lengths) -> the Motion record, with the generator's own contact
schedule as ``contacts_truth``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterator

import numpy as np
from numpy.typing import NDArray

from motionlm.errors import ConfigError
from motionlm.motion.record import Motion, Skeleton
from motionlm.motion.synthetic.body import (
    SKELETON_NAMES,
    SKELETON_PARENTS,
    BodyModel,
    com_of,
    heading_axes,
    solve_body,
    upper_body,
)
from motionlm.motion.synthetic.config import SyntheticConfig
from motionlm.motion.synthetic.hands import beside_table, choose_posture, free_arm, plan_hand, posture_weight
from motionlm.motion.synthetic.locomotion import (
    com_forward_target,
    com_lateral_target,
    pelvis_height,
    plan_feet,
    smooth,
)
from motionlm.motion.synthetic.scene import build_scene, uniform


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

    @property
    def draw_key(self) -> int:
        """The trial whose random draws this one uses (itself, or its mirror partner)."""
        return self.trial if self.mirror_of is None else self.mirror_of

    @property
    def group(self) -> str:
        """Trials of one group replay the same draws; cross-validation keeps a group in one fold."""
        return f"{self.task}/{self.draw_key:02d}"


def trial_plan(cfg: SyntheticConfig) -> list[TrialSpec]:
    """All trials in corpus order: per task, trials 0..n-1.

    Even trials walk forward, odd ones reverse. The lead foot of the forward trials alternates in
    pairs (LF, RF, LF, ...) by trial // 2; a reverse trial leads with the other foot than the
    forward trial before it. A task with a multiple of four trials is exactly balanced in direction
    and lead foot. Every trial draws its own parameters; with the opt-in ``mirror_pairs`` trial
    2j+1 replays trial 2j's draws walked the other way (its mirror image).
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
    draws = np.random.default_rng(np.random.SeedSequence([int(seed), spec.task_index, spec.draw_key, 0]))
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


def correlated_noise(rng: np.random.Generator, n: int, std_m: float, corr_samples: float) -> NDArray:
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
    model = BodyModel.of(body, cfg.subject_height_for(spec.draw_key))
    fps = cfg.frame_rate_hz
    dirn = spec.direction

    # ---- per-trial draws (fixed order: keeps a trial's output stable) ----------------------
    walk_target_m = uniform(rng, cfg.geometry.walk_length_m)
    lean0 = uniform(rng, gait.trunk_lean_rad)
    speed_swing = uniform(rng, gait.com_speed_swing_frac)
    bob_m = uniform(rng, gait.com_bob_m) * cfg.subject_height_for(spec.draw_key) / body.subject_height_m
    ground_z = cfg.geometry.beam_height_m if task.beam else 0.0
    plan = plan_feet(cfg, gait, model, rng, walk_m=walk_target_m, lead_foot=spec.lead_foot, beam=task.beam,
                     ground_z_m=ground_z, body=body)
    walk_m = plan.walk_m
    scene = build_scene(cfg, task, rng, walk_m, dirn)
    hand_seed = int(rng.integers(2 ** 63))  # the holds' draws: replayed when the posture is revised
    times = plan.times_s
    n = times.shape[0]

    # ---- the CoM plan and the posture for the supports --------------------------------------
    com_u = com_forward_target(plan, speed_swing)
    com_v = com_lateral_target(plan, body.sway_gain, fps)
    smooth_w = max(3, int(round(0.1 * fps)))
    com_u = np.maximum.accumulate(smooth(com_u, smooth_w))
    hand_sides = (("LH", 1.0, "LF", "RF"), ("RH", -1.0, "RF", "LF"))
    supports = {}
    for limb, side, _, _ in hand_sides:
        sup = scene.hand_support(int(side * dirn), dirn, walk_m, side)  # walking reverse turns left to world -y
        if sup is not None:
            supports[limb] = (side, sup)
    z_stand = scene.ground_z_m + model.ankle_m + model.leg_m - body.knee_flex_m
    yaw = -body.yaw_gain_rad_per_m * (plan.soles["LF"][:, 0] - plan.soles["RF"][:, 0])
    fwd, left = heading_axes(yaw)
    # arm swing opposite to the legs: +1 when the contralateral foot is ahead by a step
    lead = np.clip((plan.soles["RF"][:, 0] - plan.soles["LF"][:, 0]) / max(plan.step_m, 1e-3), -1.0, 1.0)
    swing = {"LH": gait.arm_swing_scale * lead, "RH": -gait.arm_swing_scale * lead}
    foot_events = np.concatenate([plan.liftoff_s, plan.landing_s])
    order = hand_sides if dirn > 0 else hand_sides[::-1]  # the world's +y hand first (mirror replays)

    def assemble(used: dict):
        """Posture for the supports ``used``, the pelvis that makes the CoM follow its plan, and
        the hands' holds on the resulting shoulder paths (hand draws replayed from hand_seed)."""
        posture = choose_posture(model, cfg.posture, z_stand, lean0, used)
        weight = posture_weight(com_u, [s for _, s in used.values()], cfg.posture.ramp_m)
        drop = posture.pelvis_drop_m * weight
        lean_fwd = lean0 + posture.extra_lean_rad * weight
        lean_side = posture.side_lean_rad * weight

        def body_at(pelvis_uv: NDArray, hands: dict[str, NDArray] | None, soles: dict[str, NDArray],
                    noise_p: NDArray | None = None):
            z = pelvis_height(plan, model, body, pelvis_uv, left, drop, fps, bob_m)
            pelvis = np.column_stack([pelvis_uv, z])
            if noise_p is not None:
                pelvis = pelvis + noise_p
            upper = upper_body(model, pelvis, fwd, left, lean_fwd, lean_side)
            sh = upper.joints
            free = {limb: free_arm(model, sh[f"shoulder_{'L' if side > 0 else 'R'}"], fwd, left, side, swing[limb],
                                   cfg.hands) for limb, side, _, _ in hand_sides}
            solved = solve_body(model, pelvis=pelvis, yaw_rad=yaw, upper=upper, soles=soles,
                                hands=free if hands is None else hands, foot_pitch_rad=plan.pitch_rad,
                                knee_flex_min_rad=plan.knee_flex_min_rad)
            return pelvis, sh, free, solved

        # pelvis: solved so that the skeleton's CoM follows the plan (two fixed-point passes)
        target = np.column_stack([com_u, com_v])
        pelvis_uv = target.copy()
        for _ in range(2):
            _, _, _, solved = body_at(pelvis_uv, None, plan.soles)
            pelvis_uv = target - (com_of(solved.joints)[:, :2] - pelvis_uv)
        _, sh, free, _ = body_at(pelvis_uv, None, plan.soles)
        hrng = np.random.default_rng(hand_seed)
        hands_pos, hands_hold, hold_log = {}, {}, {}
        for limb, side, ipsi, contra in order:
            sup = supports.get(limb, (side, None))[1]
            shoulder = sh[f"shoulder_{'L' if side > 0 else 'R'}"]
            free_hand = free[limb]
            if sup is not None and sup.kind == "table":  # a free hand hangs beside the table, not in it
                free_hand = beside_table(free_hand, shoulder, sup, cfg.hands)
            pos, hold, log = plan_hand(times, shoulder, free_hand, sup, model, cfg.hands, hrng, side,
                                       plan.swings_of(contra), plan.swings_of(ipsi), foot_events)
            hands_pos[limb], hands_hold[limb], hold_log[limb] = pos, hold, log
        return posture, body_at, pelvis_uv, hands_pos, hands_hold, hold_log

    posture, body_at, pelvis_uv, hands_pos, hands_hold, hold_log = assemble(supports)
    held = {limb: v for limb, v in supports.items() if hold_log[limb]}
    if len(held) < len(supports):  # a support out of reach even so: do not lean towards it
        posture, body_at, pelvis_uv, hands_pos, hands_hold, hold_log = assemble(held)

    # ---- measurement noise on the IK targets, then the skeleton with exact lengths -----------
    nrng = rng if noise_rng is None else noise_rng
    corr = cfg.noise_corr_s * fps
    noise = {name: correlated_noise(nrng, n, cfg.noise_std_m, corr) for name in ("LF", "RF", "LH", "RH", "pelvis")}
    soles_noisy = {f: plan.soles[f] + noise[f] for f in ("LF", "RF")}
    hands_noisy = {h: hands_pos[h] + noise[h] for h in ("LH", "RH")}
    pelvis, _, _, solved = body_at(pelvis_uv, hands_noisy, soles_noisy, noise_p=noise["pelvis"])
    skel_path = solved.stacked()

    # ---- path frame -> world --------------------------------------------------------------------
    x_start = 0.0 if dirn > 0 else walk_m

    def to_world(a: NDArray) -> NDArray:
        out = np.array(a, dtype=np.float64, copy=True)
        out[..., 0] = x_start + dirn * a[..., 0]
        out[..., 1] = dirn * a[..., 1]
        return out

    skel_world = to_world(skel_path)
    joints_world = {name: skel_world[:, j] for j, name in enumerate(SKELETON_NAMES)}
    com = com_of(joints_world)
    heading = yaw + (0.0 if dirn > 0 else math.pi)
    c, s_ = np.cos(heading), np.sin(heading)
    R = np.zeros((n, 3, 3))
    R[:, 0, 0], R[:, 1, 0] = c, s_
    R[:, 0, 1], R[:, 1, 1] = -s_, c
    R[:, 2, 2] = 1.0
    points_world = {"LF": to_world(solved.soles["LF"]), "RF": to_world(solved.soles["RF"]),
                    "LH": joints_world["hand_L"], "RH": joints_world["hand_R"], "pelvis": joints_world["pelvis"]}
    truth = {"LF": plan.stance["LF"], "RF": plan.stance["RF"], "LH": hands_hold["LH"], "RH": hands_hold["RH"]}
    meta = {
        "source": f"synthetic/{spec.task}/{spec.trial:02d}",
        "generator": "motionlm.motion.synthetic",
        "task": spec.task,
        "trial": spec.trial,
        "group": spec.group,
        "direction": "forward" if dirn > 0 else "reverse",
        "lead_foot": spec.lead_foot,
        "mirror_of": spec.mirror_of,
        "seed": seed,
        "subject_height_m": round(model.height_m, 6),
        "subject_mass_kg": round(model.mass_kg, 6),
        "arm_length_m": round(model.arm_m, 6),
        "leg_length_m": round(model.leg_m, 6),
        "frame_rate_hz": fps,
        "walk_length_m": round(walk_m, 6),
        "step_length_m": round(plan.step_m, 6),
        "cadence_steps_per_min": round(plan.cadence_steps_per_min, 6),
        "double_support_frac": round(plan.double_support_frac, 6),
        "step_width_m": round(plan.step_width_m, 6),
        "com_bob_plan_m": round(bob_m, 6),
        "com_speed_swing_plan": round(speed_swing, 6),
        "beam": task.beam,
        "supports": list(task.supports),
        "posture": {"pelvis_drop_m": round(posture.pelvis_drop_m, 6), "side_lean_rad": round(posture.side_lean_rad, 6),
                    "extra_lean_rad": round(posture.extra_lean_rad, 6)},
        "ik_clamped_frames": dict(solved.clamped_frames),
    }
    return Motion(times_s=times, points_world_m=points_world, com_world_m=com, R_world_body=R,
                  surfaces=scene.surfaces, skeleton=Skeleton(names=SKELETON_NAMES, parents=SKELETON_PARENTS, p_world_m=skel_world),
                  contacts_truth=truth, meta=meta)


__all__ = ["TrialSpec", "correlated_noise", "generate_motions", "generate_trial", "trial_plan", "trial_rngs"]
