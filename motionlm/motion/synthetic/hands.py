"""The hands' job: a posture that brings the supports within reach, free arm swing, and holds.

All in the walk's path frame (u along the walk, v to the walker's left, z up).

- **Posture** (:func:`choose_posture`): per trial the least knee bend (pelvis drop), sideways and
  extra forward trunk lean that bring every support of the trial within ``base_reach_frac`` of the
  arm's length directly beside the shoulder. It blends in before the supports begin and out after
  they end (:func:`posture_weight`). A handrail at hip height needs little of it; a 0.72-0.76 m
  table needs a bent knee and a lean ("pressed with a straighter arm and some forward lean").
- **Free arms** (:func:`free_arm`): a pendulum from the shoulder, opposite to the legs, with
  fixed segment lengths (forward kinematics, so a free hand is always within reach).
- **Holds** (:func:`plan_hand`): a hand is placed ahead of its shoulder on the support at a
  drawn ``grasp_reach_frac`` of the arm's length, held fixed in the world while the shoulder
  passes over it, and released before the shoulder-to-hand distance exceeds a drawn
  ``release_reach_frac`` (< 1: a margin); it then moves forward and is placed again, or, past the
  support's end, returns to its free swing. Moves start on a leg's swing (a random leg per move,
  the contralateral one more often) with random timing, so hand and foot events are coordinated
  but not locked. Loops run over hand moves (a handful per trial), never over frames.
- **Tables** (:func:`beside_table`, :func:`plan_hand`): a free hand hangs at least
  :data:`TABLE_CLEARANCE_M` beside the table's near edge (a smooth minimum of its lateral
  position, at the same shoulder distance); a move onto the top rises above it before it crosses
  the near edge, and a move off it crosses the edge before it descends (per-axis timing windows of
  minimum-jerk profiles). Every hand path is C2 (no velocity or acceleration steps) and never
  enters the table; the tests check it, nothing clamps a frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from motionlm.motion.synthetic.body import UP, BodyModel, trunk_axes
from motionlm.motion.synthetic.config import HandParams, PostureParams
from motionlm.motion.synthetic.locomotion import minjerk
from motionlm.motion.synthetic.scene import HandSupport, uniform

#: How far a grasping hand centre may sit beside a handrail's axis (the grasp jitter is clipped to it).
RAIL_GRIP_LATERAL_M = 0.01

#: A free hand hangs at least this far (horizontally) beside a table's near edge.
TABLE_CLEARANCE_M = 0.04

#: Share of a move onto a table by which the hand has risen to the grasp's height (the near edge is
#: crossed after it); a move off a table crosses the near edge before this share from its end.
TABLE_RISE_SHARE = 0.55

#: Width (metres) of the smooth minimum that keeps a free hand beside a table (:func:`beside_table`).
TABLE_SOFT_M = 0.01

_TAU_GRID = np.linspace(0.0, 1.0, 2001)


def minjerk_inverse(share: float) -> float:
    """The time share 0..1 at which a minimum-jerk profile (:func:`minjerk`) reaches ``share``."""
    return float(np.interp(np.clip(share, 0.0, 1.0), minjerk(_TAU_GRID), _TAU_GRID))


#: Share of a move over which its lift arc rises (and, at its end, falls): quick enough that a
#: capture system sees the hand leave and land within a few frames of the hold's end and start.
LIFT_SHARE = 0.3


def lift_bump(tau: NDArray) -> NDArray:
    """0..1..0 over tau 0..1: a minimum-jerk rise over the first :data:`LIFT_SHARE`, level, and a
    minimum-jerk fall over the last; zero velocity and acceleration at both ends, so the arc a
    moving hand adds above the straight line leaves and lands without a jolt."""
    t = np.clip(tau, 0.0, 1.0)
    return minjerk(t / LIFT_SHARE) * minjerk((1.0 - t) / LIFT_SHARE)


def table_edges(sup: HandSupport, params: HandParams) -> tuple[float, float, float]:
    """(sign of the table's side, its near edge's distance from the walk line, its top's height)
    of a table support (the grasp sits ``table_inset_m`` inside the edge, ``contact_offset_m`` above the top)."""
    return float(np.sign(sup.v_m)), abs(sup.v_m) - params.table_inset_m, sup.z_m - params.contact_offset_m


def beside_table(free: NDArray, shoulder: NDArray, sup: HandSupport, params: HandParams) -> NDArray:
    """A free hand path (T, 3) kept at least :data:`TABLE_CLEARANCE_M` beside a table's near edge:
    its lateral position goes through a smooth minimum (width :data:`TABLE_SOFT_M`; a hand well
    inside the limit moves by less than a micrometre) and its other two components are scaled so
    that the shoulder-to-hand distance stays what the arm gave (the hand stays within reach)."""
    sign, v_edge, _ = table_edges(sup, params)
    limit = v_edge - TABLE_CLEARANCE_M
    lat = sign * free[:, 1]
    lat_new = lat - TABLE_SOFT_M * np.logaddexp(0.0, (lat - limit) / TABLE_SOFT_M)  # < limit everywhere
    r = free - shoulder  # (T, 3)
    r_v = sign * lat_new - shoulder[:, 1]
    rest2 = r[:, 0] ** 2 + r[:, 2] ** 2
    scale = np.sqrt(np.maximum(np.sum(r ** 2, axis=1) - r_v ** 2, 0.0) / np.maximum(rest2, 1e-12))
    return shoulder + np.column_stack([r[:, 0] * scale, r_v, r[:, 2] * scale])


@dataclass(frozen=True, slots=True)
class Posture:
    pelvis_drop_m: float
    side_lean_rad: float  # towards the walker's left (+)
    extra_lean_rad: float  # forward, on top of the gait's trunk lean
    base_reach: dict[str, float]  # per hand with a support: distance beside the shoulder / arm length


def _base_reach(model: BodyModel, pelvis_z: NDArray, lean_rad: NDArray, side_rad: NDArray, side: float,
                sup: HandSupport) -> NDArray:
    """Shoulder-to-support distance over the arm's length with the hand beside the shoulder, for
    postures given as arrays (pelvis height, forward lean, side lean; one value per posture)."""
    n = lean_rad.shape[0]
    fwd, left = np.tile([1.0, 0.0, 0.0], (n, 1)), np.tile([0.0, 1.0, 0.0], (n, 1))
    d, lt = trunk_axes(fwd, left, lean_rad, side_rad)
    sh_y = model.trunk_m * d[:, 1] + side * model.shoulder_half_m * lt[:, 1]
    sh_z = pelvis_z + model.trunk_m * d[:, 2] + side * model.shoulder_half_m * lt[:, 2]
    return np.hypot(sh_y - sup.v_m, sh_z - sup.z_m) / model.arm_m


def choose_posture(model: BodyModel, params: PostureParams, pelvis_z_m: float, lean_rad: float,
                   supports: dict[str, tuple[float, HandSupport]]) -> Posture:
    """The least posture change (pelvis drop, side lean, extra forward lean; a small grid search)
    that brings each support within ``base_reach_frac`` beside its shoulder; where none does, the
    one that comes closest. supports: hand -> (side +1 left / -1 right, support)."""
    if not supports:
        return Posture(0.0, 0.0, 0.0, {})
    drops = np.linspace(0.0, params.max_pelvis_drop_m, 8)
    sides = np.linspace(-params.max_side_lean_rad, params.max_side_lean_rad, 11)
    extras = np.linspace(0.0, params.max_extra_lean_rad, 6)
    d, s, e = (a.ravel() for a in np.meshgrid(drops, sides, extras, indexing="ij"))  # itertools.product order
    reach = {h: _base_reach(model, pelvis_z_m - d, lean_rad + e, s, side, sup) for h, (side, sup) in supports.items()}
    worst = np.max(np.stack(list(reach.values())), axis=0)
    excess = np.maximum(worst - params.base_reach_frac, 0.0)
    cost = d / 0.05 + np.abs(s) / 0.15 + e / 0.2
    best = int(np.lexsort((cost, excess))[0])  # the least excess first, then the least cost (ties: grid order)
    return Posture(float(d[best]), float(s[best]), float(e[best]), {h: float(r[best]) for h, r in reach.items()})


def posture_weight(pelvis_u_m: NDArray, supports: list[HandSupport], ramp_m: float) -> NDArray:
    """0..1 per frame: 1 while the pelvis is near the supports' span (from ``ramp_m`` before the
    first begins to ``ramp_m / 2`` after the last ends), a minimum-jerk blend over ``ramp_m`` on each side."""
    if not supports:
        return np.zeros_like(pelvis_u_m)
    u0 = min(s.u_start_m for s in supports) - ramp_m
    u1 = max(s.u_end_m for s in supports) + 0.5 * ramp_m
    ramp = max(ramp_m, 1e-3)
    return minjerk((pelvis_u_m - (u0 - ramp)) / ramp) * minjerk(((u1 + ramp) - pelvis_u_m) / ramp)


def free_arm(model: BodyModel, shoulder: NDArray, fwd: NDArray, left: NDArray, side: float, swing: NDArray,
             params: HandParams) -> NDArray:
    """A free hand (T, 3): the arm hangs from the shoulder and swings by ``swing`` (-1..1) times
    the amplitude; the elbow flexes a little more when the arm swings forward. Exact lengths."""
    alpha = params.shoulder_rest_rad + params.swing_amplitude_rad * swing
    beta = params.elbow_flex_rad + 0.5 * np.maximum(params.swing_amplitude_rad * swing, 0.0)
    abd = 0.05  # the arm hangs slightly out from the trunk

    def direction(angle: NDArray) -> NDArray:
        d = np.sin(angle)[:, None] * fwd + side * np.sin(abd) * left - (np.cos(angle) * np.cos(abd))[:, None] * UP
        return d / np.linalg.norm(d, axis=1, keepdims=True)

    elbow = shoulder + model.upper_arm_m * direction(alpha)
    return elbow + (model.forearm_m + model.hand_m) * direction(alpha + beta)


def plan_hand(times_s: NDArray, shoulder: NDArray, free: NDArray, sup: HandSupport | None, model: BodyModel,
              params: HandParams, rng: np.random.Generator, side: float,
              contra_swings: list[tuple[float, float]], ipsi_swings: list[tuple[float, float]],
              foot_events_s: NDArray | None = None) -> tuple[NDArray, NDArray, list[dict]]:
    """Hand path (T, 3), its holding track (T,) bool and one record per hold (grasp/release frames
    and shoulder-to-hand distances over the arm's length).

    foot_events_s: the feet's lift-off and landing times; a hand move that would start or end
    within ``event_gap_s`` of one is shifted away from it (people do not release a hand and lift
    a foot in the same instant, and a capture system could not tell the order).

    On a table (``sup.kind == "table"``; ``free`` kept beside it by :func:`beside_table`) a move
    from the free swing onto the top rises to the grasp's height before it crosses the near edge,
    and a move from the top to the free swing crosses the edge before it descends; a move along
    the top stays above it (the arc). Every move starts and ends with the velocity and
    acceleration of the path it joins."""
    n = times_s.shape[0]
    pos = free.copy()
    hold = np.zeros(n, dtype=bool)
    holds: list[dict] = []
    if sup is None or not contra_swings or not ipsi_swings:
        return pos, hold, holds
    fps = 1.0 / (times_s[1] - times_s[0])
    arm = model.arm_m
    lo, hi = sup.u_start_m + params.edge_margin_m, sup.u_end_m - params.edge_margin_m
    legs = {name: (np.array([int(round(t * fps)) for t, _ in sw]), np.array([max(2, int(round(d * fps))) for _, d in sw]))
            for name, sw in (("contra", contra_swings), ("ipsi", ipsi_swings))}
    min_hold = max(1, int(round(params.min_hold_s * fps)))
    events = np.sort(np.round(np.asarray(foot_events_s if foot_events_s is not None else [], dtype=float) * fps))
    gap = int(round(params.event_gap_s * fps))

    def away_from_feet(i: int, n_tr: int) -> int:
        """Start frame i moved (later) until neither it nor the move's end i + n_tr lies within
        ``gap`` frames of a foot event."""
        if events.size == 0 or gap == 0:
            return i
        for _ in range(8):
            near = events[(np.abs(events - i) < gap) | (np.abs(events - (i + n_tr)) < gap)]
            if near.size == 0:
                break
            i = int(max(near.max() + gap, i + 1)) if np.any(np.abs(near - i) < gap) else int(i + gap)
        return i

    def pick_leg() -> tuple[NDArray, NDArray]:
        return legs["ipsi" if rng.random() < params.ipsilateral_frac else "contra"]

    def move_starts(lift: NDArray, swing: NDArray) -> NDArray:
        """Start frame of a move timed on each swing of a leg (offset and jitter drawn per swing)."""
        jitter = params.phase_jitter_s * fps * rng.standard_normal(lift.size)
        return np.round(lift + params.phase_offset_frac * swing + jitter).astype(int)

    def grasp_point(i: int) -> NDArray | None:
        """A grasp placed ahead of the shoulder at frame i, at a drawn share of the arm's length,
        or None where the support lies beyond that reach beside the shoulder."""
        lateral = params.grasp_jitter_m * rng.standard_normal()
        if sup.kind == "handrail":  # a hand wraps the rail: its centre cannot stray beside it
            lateral = float(np.clip(lateral, -RAIL_GRIP_LATERAL_M, RAIL_GRIP_LATERAL_M))
        s = shoulder[min(i, n - 1)]
        g = np.array([0.0, sup.v_m + side * lateral, sup.z_m])
        beside = float(np.hypot(s[1] - g[1], s[2] - g[2]))  # the distance with the hand beside the shoulder
        # the drawn reach, or (where the support sits farther out) a little ahead of beside, but
        # always short of the release range
        r = max(uniform(rng, params.grasp_reach_frac) * arm, beside + 0.03 * arm)
        if r > params.release_reach_frac[0] * arm - 0.02 * arm:
            return None
        ahead2 = r ** 2 - beside ** 2
        g[0] = s[0] + np.sqrt(ahead2)
        return g

    def windows(i0: int, i1: int, start: NDArray | None, end: NDArray | None) -> list[tuple[float, float]]:
        """Per axis (u, v, z) the share (t0, t1) of the move over which it runs its minimum-jerk
        profile: the whole move, except between the free swing and a table's top, where the
        near edge is crossed only while the hand is at the grasp's height or above."""
        if sup.kind != "table" or (start is None) == (end is None):
            return [(0.0, 1.0)] * 3
        sign, v_edge, _ = table_edges(sup, params)
        g = end if start is None else start
        free_lat = float(np.max(sign * free[i0:i1, 1]))  # < v_edge (beside_table)
        g_lat = sign * g[1]
        if start is None:  # onto the top: the lateral profile is still short of the edge (share q) at TABLE_RISE_SHARE
            m = minjerk_inverse((v_edge - free_lat) / max(g_lat - free_lat, 1e-9))
            t0 = max(0.0, (TABLE_RISE_SHARE - m) / max(1.0 - m, 1e-9))
            return [(0.0, 1.0), (t0, 1.0), (0.0, TABLE_RISE_SHARE)]
        # off the top: past the edge (share p of the lateral profile) before the descent begins
        m = minjerk_inverse((g_lat - v_edge) / max(g_lat - free_lat, 1e-9))
        t1 = min(1.0, (1.0 - TABLE_RISE_SHARE) / max(m, 1e-9))
        return [(0.0, 1.0), (0.0, t1), (1.0 - TABLE_RISE_SHARE, 1.0)]

    def move(i0: int, n_tr: int, start: NDArray | None, end: NDArray | None) -> int:
        """Fill frames i0..i0+n_tr with a minimum-jerk move (per-axis windows, plus the lift arc);
        None means "the free swing"."""
        i1 = min(i0 + n_tr, n)
        if i1 <= i0:
            return i0
        tau = (np.arange(i0, i1) - i0) / max(n_tr, 1)
        sm = np.column_stack([minjerk((tau - t0) / (t1 - t0)) for t0, t1 in windows(i0, i1, start, end)])  # (k, 3)
        a = free[i0:i1] if start is None else start[None, :]
        b = free[i0:i1] if end is None else end[None, :]
        seg = (1 - sm) * a + sm * b
        seg[:, 2] += params.lift_m * lift_bump(tau)
        pos[i0:i1] = seg
        return i1

    def duration(swing_n: int) -> int:
        n_move = int(round(swing_n * uniform(rng, params.move_swing_frac)))
        return max(3, min(n_move, int(round(params.move_max_s * fps))))

    # first reach: the earliest move (timed on either leg's swing) whose grasp lands inside the support
    lift = np.concatenate([legs["contra"][0], legs["ipsi"][0]])
    swing = np.concatenate([legs["contra"][1], legs["ipsi"][1]])
    by_time = np.argsort(lift, kind="stable")
    lift, swing = lift[by_time], swing[by_time]
    g, i0, n_tr = None, 0, 0
    for k, start in enumerate(move_starts(lift, swing)):
        n_tr = duration(int(swing[k]))
        i0 = away_from_feet(max(int(start), 0), n_tr)
        cand = grasp_point(i0 + n_tr)
        if cand is None:
            continue
        if cand[0] >= lo:
            g = cand if cand[0] <= hi else None
            break
    if g is None or i0 + n_tr >= n:
        return pos, hold, holds
    i = move(i0, n_tr, None, g)
    while i < n:
        limit = uniform(rng, params.release_reach_frac) * arm
        dist = np.linalg.norm(shoulder[i:] - g, axis=1)
        beyond = np.flatnonzero(dist > limit)
        i_lim = n if beyond.size == 0 else i + int(beyond[0])  # the last frame still within the limit is i_lim - 1
        lift, swing = pick_leg()
        starts = move_starts(lift, swing)
        ok = np.flatnonzero((starts >= i + min_hold) & (starts < i_lim))
        if ok.size:
            k = int(ok[-1]) if (ok.size == 1 or rng.random() < 0.6) else int(ok[-2])
            i_rel, n_tr = int(starts[k]), duration(int(swing[k]))
        else:
            i_rel = max(i + 1, i_lim - int(round(rng.uniform(0.0, 0.1) * fps)))
            n_tr = duration(int(np.median(swing)))
        i_rel = away_from_feet(i_rel, n_tr)
        if i_rel >= i_lim:  # shifting it later would hold the hand beyond its reach limit: go earlier
            i_rel = i_lim - 1
            for _ in range(4 * gap):
                if i_rel <= i + 1 or not np.any((np.abs(events - i_rel) < gap) | (np.abs(events - (i_rel + n_tr)) < gap)):
                    break
                i_rel -= 1
        i_rel = min(i_rel, n)
        pos[i:i_rel] = g
        hold[i:i_rel] = True
        holds.append({"grasp": i, "release": i_rel - 1,
                      "reach_grasp": float(np.linalg.norm(shoulder[i] - g) / arm),
                      "reach_release": float(np.linalg.norm(shoulder[i_rel - 1] - g) / arm)})
        if i_rel >= n:
            break
        nxt = grasp_point(i_rel + n_tr) if i_rel + n_tr < n else None
        if nxt is None or nxt[0] > hi:
            move(i_rel, n_tr, g, None)  # support ends (or out of reach): back to the free swing
            break
        i = move(i_rel, n_tr, g, nxt)
        g = nxt
    return pos, hold, holds


__all__ = ["Posture", "RAIL_GRIP_LATERAL_M", "LIFT_SHARE", "TABLE_CLEARANCE_M", "TABLE_RISE_SHARE", "beside_table", "choose_posture",
           "free_arm", "lift_bump", "minjerk_inverse", "plan_hand", "posture_weight", "table_edges"]
