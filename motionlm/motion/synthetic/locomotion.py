"""The legs' job: a footstep plan, the swing feet, and the CoM / pelvis path that goes with them.

All in the walk's path frame (u along the walk, v to the walker's left, z up), vectorised over
frames (loops run over steps).

- **Footsteps**: stand, a first step of the lead foot, strides alternating feet, a closing step,
  stand. On the floor the walk starts and ends with the feet side by side; on the beam the feet
  stand in tandem on its line (centres ``beam_tandem_gap_m`` apart, never overlapping). Step
  length, cadence, double-support share and step width are drawn per trial; each step jitters in
  length and duration, and each foot placement scatters laterally (``step_width_sd_m``).
- **Pre-swing** (:func:`preswing_profile`): each leg's least knee flexion (``min_knee_flex_rad``
  in stance, ``toe_off_knee_flex_rad`` at toe-off) and its foot's planned heel rise
  (``toe_off_pitch_rad`` at toe-off) ramp up before each lift-off and down in early swing, so the
  knee flexes through pre-swing and never reaches the straight knee's singularity.
- **Swing feet**: minimum-jerk paths with a clearance arc and a small outward arc past the
  stance foot (wide on the beam, where the feet share one line).
- **CoM forward path**: over each stance foot at mid single support, with the forward speed
  ``mean * (1 - a cos(2 pi phase))`` between those moments (slowest at mid-stance, fastest in
  double support, as an inverted pendulum), starting and ending at rest with smooth Hermite ramps.
- **CoM lateral path**: towards the stance foot (``sway_gain``), smoothed over a step.
- **Pelvis height**: standing height less ``knee_flex_m``, falling by the trial's ``com_bob_m``
  between two mid single supports (a cosine: lowest in double support), and lowered further
  wherever a hip could not reach its foot's ankle (heel raised up to ``max_heel_rise_rad``) with
  its knee at the leg's least flexion and ``leg_reach_margin_m`` to spare; the result is morphologically opened (a moving minimum) before
  it is smoothed, so the smoothed height never exceeds what the legs reach: no leg ever stretches.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from motionlm.motion.synthetic.body import BodyModel
from motionlm.motion.synthetic.config import BodyParams, GaitParams, SyntheticConfig
from motionlm.motion.synthetic.scene import uniform

FEET = ("LF", "RF")


def other(foot: str) -> str:
    return "RF" if foot == "LF" else "LF"


def minjerk(tau: NDArray) -> NDArray:
    tau = np.clip(tau, 0.0, 1.0)
    return tau ** 3 * (10.0 - 15.0 * tau + 6.0 * tau ** 2)


def swing_profile(tau: NDArray, skip_start: float, skip_end: float) -> NDArray:
    """Forward progress 0..1 of a swing foot: the part [skip_start, 1 - skip_end] of a
    minimum-jerk curve, so the foot leaves the ground already moving (toe-off) and still moves a
    little at heel strike."""
    a, b = float(skip_start), 1.0 - float(skip_end)
    m0, m1 = float(minjerk(np.array(a))), float(minjerk(np.array(b)))
    return (minjerk(a + (b - a) * np.clip(tau, 0.0, 1.0)) - m0) / (m1 - m0)


def smooth(x: NDArray, width: int) -> NDArray:
    """Moving average with a Hann window of ``width`` samples along axis 0, edges held."""
    if width < 3:
        return x
    w = np.hanning(width + 2)[1:-1]
    w /= w.sum()
    pad = width // 2
    if x.ndim == 1:
        xp = np.concatenate([np.full(pad, x[0]), x, np.full(width - pad - 1, x[-1])])
        return np.convolve(xp, w, mode="valid")
    return np.stack([smooth(x[:, j], width) for j in range(x.shape[1])], axis=1)


def opened_smooth(cap: NDArray, width: int) -> NDArray:
    """A smooth curve that never exceeds ``cap``: a moving minimum of ``width`` samples, then a
    Hann average of the same width (each average only mixes values that are <= cap here)."""
    if width < 3:
        return cap
    half = width // 2
    padded = np.concatenate([np.full(half, cap[0]), cap, np.full(half, cap[-1])])
    lowered = np.lib.stride_tricks.sliding_window_view(padded, 2 * half + 1).min(axis=1)
    return np.minimum(smooth(lowered, width), cap)


@dataclass(frozen=True, slots=True)
class FootPlan:
    """The footsteps of one trial and the feet's trajectories (path frame)."""

    times_s: NDArray  # (T,)
    soles: dict[str, NDArray]  # foot -> (T, 3) clean sole points (of the flat foot)
    pitch_rad: dict[str, NDArray]  # foot -> (T,) planned heel rise about the ball (pre-swing, early swing)
    knee_flex_min_rad: dict[str, NDArray]  # foot -> (T,) the least knee flexion of its leg
    stance: dict[str, NDArray]  # foot -> (T,) bool
    order: tuple[str, ...]  # foot of each step
    liftoff_s: NDArray  # (n_steps,)
    swing_s: NDArray  # (n_steps,)
    land_u_m: NDArray  # (n_steps,)
    step_m: float  # nominal step length of the trial
    start_u_m: dict[str, float]
    ground_z_m: float
    walk_m: float  # where the leading foot comes to rest (a whole number of steps)
    cadence_steps_per_min: float
    double_support_frac: float
    step_width_m: float

    @property
    def landing_s(self) -> NDArray:
        return self.liftoff_s + self.swing_s

    def swings_of(self, foot: str) -> list[tuple[float, float]]:
        """(lift-off time, swing duration) of each step of ``foot``."""
        return [(float(t), float(d)) for t, d, f in zip(self.liftoff_s, self.swing_s, self.order) if f == foot]


def plan_feet(cfg: SyntheticConfig, gait: GaitParams, model: BodyModel, rng: np.random.Generator, *,
              walk_m: float, lead_foot: str, beam: bool, ground_z_m: float, body: BodyParams) -> FootPlan:
    """Footsteps and foot trajectories of one trial (draws from ``rng`` in a fixed order).

    walk_m: the walk's target length; the plan walks a whole number of its drawn steps, so its own
    ``walk_m`` lies within half a step of it."""
    scale = model.height_m / body.subject_height_m  # gait lengths are for the default subject
    fps = cfg.frame_rate_hz
    cadence = uniform(rng, gait.cadence_steps_per_min)
    step_nominal = uniform(rng, gait.step_length_m) * scale
    ds_frac = uniform(rng, gait.double_support_frac)
    width = uniform(rng, gait.step_width_m) * scale
    swing_h = uniform(rng, gait.swing_height_m) * scale
    t_stand0 = uniform(rng, cfg.stand_start_s)
    t_stand1 = uniform(rng, cfg.stand_end_s)
    gap0 = uniform(rng, cfg.geometry.beam_tandem_gap_m) * scale if beam else 0.0
    gap1 = uniform(rng, cfg.geometry.beam_tandem_gap_m) * scale if beam else 0.0
    jit = gait.step_jitter_frac

    start_u = {lead_foot: 0.0, other(lead_foot): gap0}  # on the beam the lead foot starts behind
    # the walk is a whole number of the drawn steps: its length lands within half a step of walk_m
    n_steps = max(2, int(round((walk_m - gap0) / step_nominal)))
    step_m = step_nominal
    walk_m = gap0 + n_steps * step_m
    # step-to-step variation of each step's length (not of the landing positions, which would
    # make neighbouring steps differ twice as much), the walk's end kept
    steps = step_m * np.maximum(1.0 + jit * rng.standard_normal(n_steps), 0.5)
    land_u = gap0 + np.cumsum(steps) * (n_steps * step_m / steps.sum())
    closing = walk_m - gap1  # the trailing foot comes beside (floor) or behind (beam) the leader
    if closing - (land_u[-2] if n_steps >= 2 else 0.0) > 0.08 * scale:
        land_u = np.append(land_u, closing)
    order = tuple(lead_foot if k % 2 == 0 else other(lead_foot) for k in range(len(land_u)))
    n_land = len(land_u)
    period = 60.0 / cadence * (1.0 + jit * rng.standard_normal(n_land))
    swing_s = (1.0 - ds_frac) * period
    ds_s = ds_frac * period
    half = width / 2.0
    nominal_v = {"LF": half, "RF": -half}
    # each landing scatters laterally about its foot's line, standardised over the steady steps
    # (after the first, before the two that end standing) to zero mean and exactly
    # step_width_sd_m, so that no short trial comes out with equal widths by chance
    z = rng.standard_normal(n_land)
    lo, hi = (1, n_land - 2) if n_land >= 5 else (0, n_land)
    steady = z[lo:hi]
    z[lo:hi] = (steady - steady.mean()) / max(float(steady.std(ddof=1)) if steady.size > 1 else 1.0, 1e-9)
    side_sign = np.array([1.0 if f == "LF" else -1.0 for f in order])  # outward positive: a mirrored walk mirrors it
    land_v = np.array([nominal_v[f] for f in order]) + side_sign * gait.step_width_sd_m * z
    if beam:
        lim = max(cfg.geometry.beam_width_m / 2 - 0.02, 0.0)
        land_v = np.clip(land_v, -lim, lim)
    if len(land_u) > n_steps:
        land_v[-1] = nominal_v[order[-1]]  # the closing step: back to the standing width
    liftoff = t_stand0 + np.concatenate([[0.0], np.cumsum(period)[:-1]])
    t_end = liftoff[-1] + swing_s[-1] + ds_s[-1] + t_stand1
    n = int(math.floor(t_end * fps)) + 1
    times = np.arange(n) / fps
    soles = {f: np.zeros((n, 3)) for f in FEET}
    stance = {f: np.ones(n, dtype=bool) for f in FEET}
    prev = {f: (start_u[f], nominal_v[f]) for f in FEET}
    for f in FEET:
        soles[f][:, 0] = start_u[f]
        soles[f][:, 1] = nominal_v[f]
        soles[f][:, 2] = ground_z_m
    side = {"LF": 1.0, "RF": -1.0}
    for k, f in enumerate(order):
        i0 = int(math.ceil(liftoff[k] * fps))
        i1 = int(math.ceil((liftoff[k] + swing_s[k]) * fps))
        tau = (times[i0:i1] - liftoff[k]) / swing_s[k]
        s = swing_profile(tau, body.toe_off_skip, body.heel_strike_skip)
        (u0, v0), u1, v1 = prev[f], float(land_u[k]), float(land_v[k])
        soles[f][i0:i1, 0] = u0 + (u1 - u0) * s
        soles[f][i0:i1, 1] = v0 + (v1 - v0) * minjerk(tau) + side[f] * gait.swing_lateral_arc_m * np.sin(np.pi * tau)
        soles[f][i0:i1, 2] = ground_z_m + swing_h * np.sin(np.pi * np.clip(tau, 0, 1)) ** body.lift_power
        soles[f][i1:, 0] = u1
        soles[f][i1:, 1] = v1
        stance[f][i0:i1] = False
        prev[f] = (u1, v1)
    pre = preswing_profile(times, liftoff, swing_s, order, body)
    knee_min = {f: body.min_knee_flex_rad + (body.toe_off_knee_flex_rad - body.min_knee_flex_rad) * pre[f] for f in FEET}
    return FootPlan(times_s=times, soles=soles, pitch_rad={f: body.toe_off_pitch_rad * pre[f] for f in FEET},
                    knee_flex_min_rad=knee_min, stance=stance, order=order, liftoff_s=liftoff, swing_s=swing_s,
                    land_u_m=land_u, step_m=step_m, start_u_m=start_u, ground_z_m=ground_z_m, walk_m=walk_m,
                    cadence_steps_per_min=cadence, double_support_frac=ds_frac, step_width_m=width)


def preswing_profile(times_s: NDArray, liftoff_s: NDArray, swing_s: NDArray, order: tuple[str, ...],
                     body: BodyParams) -> dict[str, NDArray]:
    """Per foot (T,), 0..1: rising (minimum jerk) over ``heel_rise_swing_frac`` of each coming
    swing's duration to 1 at the foot's lift-off, falling back to 0 over ``heel_lower_swing_frac``
    of the swing. It shapes the planned heel rise (up to ``toe_off_pitch_rad``) and the knee's
    least flexion (``min_knee_flex_rad`` in stance, ``toe_off_knee_flex_rad`` at toe-off), so the
    knee flexes through pre-swing as in walking (Winter: about 5-10 deg in stance, 40 deg at
    toe-off) instead of in the frames after toe-off."""
    out = {f: np.zeros(times_s.shape) for f in FEET}
    for t_lo, d_s, f in zip(liftoff_s, swing_s, order):
        rise_s, lower_s = body.heel_rise_swing_frac * d_s, body.heel_lower_swing_frac * d_s
        up = minjerk((times_s - (t_lo - rise_s)) / max(rise_s, 1e-9))
        down = 1.0 - minjerk((times_s - t_lo) / max(lower_s, 1e-9))
        out[f] = np.maximum(out[f], np.where(times_s <= t_lo, up, down))
    return out


def _hermite(t: NDArray, t0: float, t1: float, p0: float, p1: float, v0: float, v1: float) -> NDArray:
    h = t1 - t0
    s = np.clip((t - t0) / h, 0.0, 1.0)
    h00, h10, h01, h11 = 2 * s ** 3 - 3 * s ** 2 + 1, s ** 3 - 2 * s ** 2 + s, -2 * s ** 3 + 3 * s ** 2, s ** 3 - s ** 2
    return h00 * p0 + h10 * h * v0 + h01 * p1 + h11 * h * v1


def com_forward_target(plan: FootPlan, speed_swing: float) -> NDArray:
    """The CoM's planned forward path u(t) (T,): over the stance foot at each mid single support of
    the steady steps, speed ``mean * (1 - a cos(2 pi phase))`` between them, rest at both ends."""
    t = plan.times_s
    mids = plan.liftoff_s + 0.5 * plan.swing_s
    # the stance foot during step k is the other foot, where it landed last (or started)
    pos = dict(plan.start_u_m)
    key_t, key_u = [], []
    for k, f in enumerate(plan.order):
        key_t.append(float(mids[k]))
        key_u.append(pos[other(f)])
        pos[f] = float(plan.land_u_m[k])
    u_start = 0.5 * sum(plan.start_u_m.values())
    u_end = 0.5 * sum(pos.values())
    inner = list(range(1, len(key_t) - 1))  # the steady steps: neither the first nor the closing one
    out = np.full(t.shape, u_start)
    if not inner:
        t_a, t_b = plan.liftoff_s[0] - 0.2, plan.landing_s[-1] + 0.35
        out = _hermite(t, t_a, t_b, u_start, u_end, 0.0, 0.0)
        return np.maximum.accumulate(out)
    a = float(speed_swing)
    speeds = [(key_u[k + 1] - key_u[k]) / (key_t[k + 1] - key_t[k]) for k in inner[:-1]] or \
             [(u_end - key_u[inner[0]]) / max(plan.landing_s[-1] - key_t[inner[0]], 1e-3)]
    v_first = speeds[0] * (1.0 - a)
    v_last = speeds[-1] * (1.0 - a)
    k0, k1 = inner[0], inner[-1]
    # start: from rest, early enough that the Hermite ramp never overshoots (v1 <= 2 * mean)
    dist0 = max(key_u[k0] - u_start, 1e-3)
    t_a = min(plan.liftoff_s[0] - 0.15, key_t[k0] - 1.6 * dist0 / max(v_first, 1e-3))
    t_a = max(t_a, 0.0)
    out = np.where(t <= key_t[k0], _hermite(t, t_a, key_t[k0], u_start, key_u[k0], 0.0, v_first), out)
    for k in inner[:-1]:
        ta, tb = key_t[k], key_t[k + 1]
        m = (t > ta) & (t <= tb)
        tau = (t[m] - ta) / (tb - ta)
        out[m] = key_u[k] + (key_u[k + 1] - key_u[k]) * (tau - a * np.sin(2 * np.pi * tau) / (2 * np.pi))
    dist1 = max(u_end - key_u[k1], 1e-3)
    t_b = max(plan.landing_s[-1] + 0.25, key_t[k1] + 1.6 * dist1 / max(v_last, 1e-3))
    t_b = min(t_b, t[-1])
    m = t > key_t[k1]
    out[m] = _hermite(t[m], key_t[k1], t_b, key_u[k1], u_end, v_last, 0.0)
    return np.maximum.accumulate(out)


def com_lateral_target(plan: FootPlan, sway_gain: float, fps: float) -> NDArray:
    """The CoM's planned lateral path v(t): towards the stance foot, smoothed over a step."""
    lf, rf = plan.soles["LF"][:, 1], plan.soles["RF"][:, 1]
    sl, sr = plan.stance["LF"], plan.stance["RF"]
    mid = 0.5 * (lf + rf)
    target = np.where(sl & ~sr, lf, np.where(sr & ~sl, rf, mid))
    win = max(3, int(round(float(np.median(plan.swing_s)) * fps)))
    return mid + sway_gain * (smooth(target, win) - smooth(mid, win))


def leg_reach_cap(model: BodyModel, body: BodyParams, cap: NDArray, *, soles: dict[str, NDArray],
                  stance: dict[str, NDArray], knee_flex_min_rad: dict[str, NDArray], pelvis_uv: NDArray,
                  left: NDArray) -> NDArray:
    """``cap`` (T,) lowered to the highest pelvis at which each hip reaches its foot's ankle with
    ``body.leg_reach_margin_m`` to spare, both feet, every frame: a stance foot may raise its
    heel up to ``body.max_heel_rise_rad``, a swing foot (toe-off, the knee folding in swing) up
    to twice that, a landing foot its toes up to ``body.max_toe_rise_rad``.

    soles: foot -> (T, 3) flat sole points; stance: foot -> (T,) bool; knee_flex_min_rad: foot ->
    (T,) the leg's least knee flexion; pelvis_uv: (T, 2) the pelvis' horizontal path; left: (T, 3)
    the heading's left axis. Shared by :func:`pelvis_height` and ``motionlm.synthesis``."""
    grid = np.linspace(0.0, 1.0, 9)
    for f, side in (("LF", 1.0), ("RF", -1.0)):
        stance_pitch = np.concatenate([body.max_heel_rise_rad * grid, -body.max_toe_rise_rad * grid[1:]])
        swing_pitch = np.concatenate([2.0 * body.max_heel_rise_rad * grid, -body.max_toe_rise_rad * grid[1:]])
        off_stance, off_swing = model.foot_offsets(stance_pitch)["ankle"], model.foot_offsets(swing_pitch)["ankle"]
        ankle = soles[f][:, None, :] + np.where(stance[f][:, None, None], off_stance[None], off_swing[None])
        reach = (model.hip_ankle_m(knee_flex_min_rad[f]) - body.leg_reach_margin_m)[:, None]  # (T, 1)
        hip_uv = pelvis_uv + side * model.hip_half_m * left[:, :2]
        horiz2 = np.sum((hip_uv[:, None, :] - ankle[..., :2]) ** 2, axis=-1)
        horiz2 = np.minimum(horiz2, (0.999 * reach) ** 2)
        cap = np.minimum(cap, np.max(ankle[..., 2] + np.sqrt(reach ** 2 - horiz2), axis=1))
    return cap


def pelvis_height(plan: FootPlan, model: BodyModel, body: BodyParams, pelvis_uv: NDArray, left: NDArray,
                  drop_m: NDArray, fps: float, bob_m: float) -> NDArray:
    """The pelvis height (T,): standing height less the knee flexion and the posture's ``drop_m``,
    capped so that each hip reaches its ankle with ``leg_reach_margin_m`` to spare (both feet,
    every frame; a foot may raise its heel up to ``body.max_heel_rise_rad`` for it), opened and
    smoothed over ``pelvis_smooth_s``."""
    z_nominal = plan.ground_z_m + model.ankle_m + model.leg_m - body.knee_flex_m
    cap = leg_reach_cap(model, body, np.full(plan.times_s.shape, z_nominal) - drop_m, soles=plan.soles,
                        stance=plan.stance, knee_flex_min_rad=plan.knee_flex_min_rad, pelvis_uv=pelvis_uv, left=left)
    # the planned rise and fall: lowest between two mid single supports (double support)
    mids = plan.liftoff_s + 0.5 * plan.swing_s
    t = plan.times_s
    dip = np.zeros_like(t)
    for ta, tb in zip(mids[:-1], mids[1:]):
        m = (t >= ta) & (t < tb)
        dip[m] = 0.5 * bob_m * (1.0 - np.cos(2 * np.pi * (t[m] - ta) / (tb - ta)))
    width = max(3, int(round(body.pelvis_smooth_s * fps)))
    return opened_smooth(np.minimum(cap, z_nominal - drop_m - dip), width)


__all__ = ["FEET", "FootPlan", "com_forward_target", "com_lateral_target", "leg_reach_cap", "minjerk", "opened_smooth",
           "other", "pelvis_height", "plan_feet", "preswing_profile", "smooth", "swing_profile"]
