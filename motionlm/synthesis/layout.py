"""Where and when each planned pose happens: the timeline, the holds, and the placement solve.

A plan of n poses becomes n consecutive intervals of constant support (the support pose of each
token). Pose i lasts ``durations_s[support_i]`` (the corpus's mean interval duration of that
support pose); its *middle time* is where its representative is placed. A *hold* is a maximal
run of consecutive poses in which one limb is in contact: the limb stays at one world point for
the whole run.

Placement (:func:`place_poses`), per axis, in the walk's frame (x along the walk, y to the left,
z up; the walker faces +x, so the body frame is the world frame):

- x: the pelvis of pose i is at ``start_position_m + position_i`` (the plan's CoM position along
  the walk); a hold's point is the mean over its poses of pelvis + representative limb offset.
- y and z: one linear least-squares problem per axis over the pelvis of every pose, every foot
  hold and every hand support line (one rail or table edge per hand window): for each pose and
  limb in contact, ``pelvis_i + rep_i[limb] = point of its hold`` (weight 1); feet holds sit on
  the ground (z known); a weak pull (``LATERAL_PRIOR``) of the pelvis towards the walk line
  fixes the lateral gauge. Supports given by a scene are fixed instead of solved.

The residuals are what the representatives cannot all satisfy at once (two shape poses of one
hold disagree about where the held limb is relative to the pelvis): they are reported per pose
(``placement_residual_m``) and are what resegmentation has to absorb.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from motionlm.errors import ConfigError
from motionlm.motion.record import LIMBS
from motionlm.segmentation.taxonomy import support_limbs, token_support

#: the placement aims for each pose to be this much nearer its own representative than any other
#: shape pose of its support pose (:func:`place_for_readback`)
READBACK_MARGIN_M = 0.03

#: weight of the pull of each pose's pelvis towards the walk line (y = 0) in the lateral solve
LATERAL_PRIOR = 0.05


@dataclass(frozen=True, slots=True)
class Hold:
    """Limb ``limb`` in contact from pose ``first`` to pose ``last`` (inclusive); ``support``: the
    index of its hand support line (-1 for a foot)."""

    limb: str
    first: int
    last: int
    support: int = -1


@dataclass(frozen=True, eq=False, kw_only=True)
class Timeline:
    """The poses' intervals: ``start_s``, ``end_s``, ``mid_s`` (n,) and the contact mask (n, 4) in
    LIMBS order."""

    tokens: tuple[str, ...]
    start_s: NDArray[np.float64]
    end_s: NDArray[np.float64]
    contact: NDArray[np.bool_]

    @property
    def mid_s(self) -> NDArray[np.float64]:
        return 0.5 * (self.start_s + self.end_s)

    def holds(self) -> list[Hold]:
        """Every hold, by limb (LIMBS order) then time."""
        out = []
        for k, limb in enumerate(LIMBS):
            c = self.contact[:, k]
            i = 0
            while i < len(c):
                if c[i]:
                    j = i
                    while j + 1 < len(c) and c[j + 1]:
                        j += 1
                    out.append(Hold(limb=limb, first=i, last=j))
                    i = j + 1
                else:
                    i += 1
        return out


def timeline(tokens: Sequence[str], durations_s: Mapping[str, float], *, start_time_s: float = 0.0,
             stand_s: float = 0.0) -> Timeline:
    """Consecutive intervals of ``tokens`` lasting ``durations_s[support pose]``; the first and
    the last pose last at least ``stand_s`` (standing still at the ends of a walk). A support pose
    without a duration raises ConfigError naming it."""
    sup = [token_support(t) for t in tokens]
    missing = sorted({s for s in sup if s not in durations_s})
    if missing:
        raise ConfigError(f"synthesis: no duration for support pose(s) {missing}; durations_s knows "
                          f"{sorted(durations_s)} (support_durations_s(corpus) gives every pose of a corpus)")
    dur = np.array([float(durations_s[s]) for s in sup])
    if not np.all(np.isfinite(dur)) or np.any(dur <= 0):
        raise ConfigError(f"synthesis: durations must be finite and > 0 s, got {dict(zip(sup, dur.tolist()))}")
    if len(dur):
        dur[0] = max(dur[0], stand_s)
        dur[-1] = max(dur[-1], stand_s)
    end = float(start_time_s) + np.cumsum(dur)
    contact = np.array([[limb in support_limbs(s) for limb in LIMBS] for s in sup], dtype=bool).reshape(len(sup), 4)
    return Timeline(tokens=tuple(tokens), start_s=end - dur, end_s=end, contact=contact)


@dataclass(frozen=True, eq=False, kw_only=True)
class Placement:
    """The solved layout: pelvis per pose (n, 3); each hold's world point (H, 3), in the order of
    ``holds``; each hand support line's (y, z) of the holding hand centre (R, 2); the residual of
    every pose (n,), the largest distance between a limb in contact and its hold point, metres."""

    holds: tuple[Hold, ...]
    pelvis_m: NDArray[np.float64]
    hold_points_m: NDArray[np.float64]
    support_yz_m: NDArray[np.float64]
    residual_m: NDArray[np.float64]
    shift_s: NDArray[np.float64] | None = None  # (H, 2) each hold's start and end moved by this (None: 0)


def place_poses(line: Timeline, offsets_m: NDArray[np.float64], positions_m: Sequence[float], *,
                ground_z_m: float, hold_support: Sequence[int], n_supports: int,
                fixed_support_yz_m: Mapping[int, tuple[float, float]] | None = None,
                start_position_m: float = 0.0, position_weight: float = math.inf,
                pose_weights: NDArray | None = None) -> Placement:
    """Solve the placement (module docstring).

    offsets_m: (n, 4, 3) each pose's representative: LF, RF, LH, RH relative to the pelvis, body
    frame (= the walk's frame). positions_m: (n,) the plan's CoM positions along the walk.
    hold_support: per hold of ``line.holds()`` the index of its hand support line (-1: a foot).
    fixed_support_yz_m: support lines whose (y, z) are given (a scene's rail or table).
    position_weight: inf keeps every pelvis at its planned position (x); a finite weight trades
    the planned positions against the holds' consistency. pose_weights: (n,) the weight of each
    pose's contact equations (default 1; :func:`place_for_readback` raises those of poses that
    would read back as another shape pose).
    """
    wts = np.ones(len(line.tokens)) if pose_weights is None else np.asarray(pose_weights, dtype=np.float64)
    holds = [Hold(h.limb, h.first, h.last, int(s)) for h, s in zip(line.holds(), hold_support)]
    n = len(line.tokens)
    fixed = dict(fixed_support_yz_m or {})
    pelvis = np.zeros((n, 3))
    pelvis[:, 0] = float(start_position_m) + np.asarray(positions_m, dtype=np.float64)
    planned_x = pelvis[:, 0].copy()
    if math.isinf(position_weight):  # x: each hold's point is the mean of where its poses put the limb
        hold_pts = np.zeros((len(holds), 3))
        for k, h in enumerate(holds):
            li = LIMBS.index(h.limb)
            sl = slice(h.first, h.last + 1)
            hold_pts[k, 0] = np.average(pelvis[sl, 0] + offsets_m[sl, li, 0], weights=wts[sl])
    else:  # x: the pelvis pulled towards its planned position with position_weight
        rows, rhs = [], []
        for k, h in enumerate(holds):
            li = LIMBS.index(h.limb)
            for i in range(h.first, h.last + 1):
                row = np.zeros(n + len(holds))
                row[i], row[n + k] = wts[i], -wts[i]
                rows.append(row)
                rhs.append(-wts[i] * offsets_m[i, li, 0])
        for i in range(n):
            row = np.zeros(n + len(holds))
            row[i] = position_weight
            rows.append(row)
            rhs.append(position_weight * planned_x[i])
        sol = np.linalg.lstsq(np.array(rows), np.array(rhs), rcond=None)[0]
        pelvis[:, 0] = sol[:n]
        hold_pts = np.zeros((len(holds), 3))
        hold_pts[:, 0] = sol[n:]
    free_sup = [r for r in range(n_supports) if r not in fixed]
    sup_col = {r: j for j, r in enumerate(free_sup)}
    foot_holds = [k for k, h in enumerate(holds) if h.support < 0]
    foot_col = {k: j for j, k in enumerate(foot_holds)}
    support_yz = np.zeros((n_supports, 2))
    for r, (y, z) in fixed.items():
        support_yz[r] = (y, z)
    for axis in (1, 2):
        # unknowns: pelvis (n), then foot holds (y only; their z is the ground), then free supports
        n_foot = len(foot_holds) if axis == 1 else 0
        n_unk = n + n_foot + len(free_sup)
        rows, rhs = [], []
        for k, h in enumerate(holds):
            li = LIMBS.index(h.limb)
            for i in range(h.first, h.last + 1):
                row = np.zeros(n_unk)
                row[i] = 1.0
                b = -offsets_m[i, li, axis]
                if h.support < 0:
                    if axis == 1:
                        row[n + foot_col[k]] = -1.0
                    else:
                        b += ground_z_m
                elif h.support in fixed:
                    b += fixed[h.support][axis - 1]
                else:
                    row[n + n_foot + sup_col[h.support]] = -1.0
                rows.append(wts[i] * row)
                rhs.append(wts[i] * b)
        for i in range(n):  # the gauge: a weak pull towards the walk line / the standing height
            row = np.zeros(n_unk)
            row[i] = LATERAL_PRIOR
            rows.append(row)
            rhs.append(0.0 if axis == 1 else LATERAL_PRIOR * (ground_z_m - float(np.mean(offsets_m[:, :2, 2]))))
        sol = np.linalg.lstsq(np.array(rows), np.array(rhs), rcond=None)[0]
        pelvis[:, axis] = sol[:n]
        for k, h in enumerate(holds):
            if h.support < 0:
                hold_pts[k, axis] = sol[n + foot_col[k]] if axis == 1 else ground_z_m
            elif h.support in fixed:
                hold_pts[k, axis] = fixed[h.support][axis - 1]
            else:
                hold_pts[k, axis] = sol[n + n_foot + sup_col[h.support]]
        for r in free_sup:
            support_yz[r, axis - 1] = sol[n + n_foot + sup_col[r]]
    residual = np.zeros(n)
    for k, h in enumerate(holds):
        li = LIMBS.index(h.limb)
        for i in range(h.first, h.last + 1):
            err = float(np.linalg.norm(pelvis[i] + offsets_m[i, li] - hold_pts[k]))
            residual[i] = max(residual[i], err)
    return Placement(holds=tuple(holds), pelvis_m=pelvis, hold_points_m=hold_pts, support_yz_m=support_yz,
                     residual_m=residual)


def readback_margins(place: Placement, offsets_m: NDArray, line: Timeline,
                     representatives: Mapping[str, NDArray]) -> NDArray:
    """(n,) how much nearer each pose's placed 12-D vector is to its own representative than to the
    nearest other shape pose of its support pose (metres; negative: it would read back as that
    one; inf where its support pose has one shape pose). The vector: hold point - pelvis for a
    limb in contact, the representative's offset for a free one; classification as
    :meth:`~motionlm.segmentation.shapes.ShapePoseCatalogue.classify` does it (nearest representative)."""
    by_support: dict[str, list[str]] = {}
    for t in representatives:
        by_support.setdefault(token_support(t), []).append(t)
    vec = np.array(offsets_m, dtype=np.float64, copy=True)
    for k, h in enumerate(place.holds):
        li = LIMBS.index(h.limb)
        vec[h.first:h.last + 1, li] = place.hold_points_m[k] - place.pelvis_m[h.first:h.last + 1]
    out = np.full(len(line.tokens), np.inf)
    for i, t in enumerate(line.tokens):
        others = [c for c in by_support[token_support(t)] if c != t]
        if not others:
            continue
        v = vec[i].reshape(12)
        own = np.linalg.norm(np.asarray(representatives[t], dtype=np.float64).reshape(12) - v)
        nearest = min(np.linalg.norm(np.asarray(representatives[c], dtype=np.float64).reshape(12) - v) for c in others)
        out[i] = nearest - own
    return out


def place_for_readback(line: Timeline, offsets_m: NDArray, positions_m: Sequence[float],
                       representatives: Mapping[str, NDArray], *, scale: float = 1.0, rounds: int = 12,
                       gain: float = 2.0, margin_m: float = READBACK_MARGIN_M, **kwargs) -> Placement:
    """:func:`place_poses`, then, while some pose's readback margin (:func:`readback_margins`,
    representatives times ``scale``) is below ``margin_m``, its contact equations weighted
    ``gain`` times more (at most ``rounds`` times): the holds' compromise leans towards the poses
    whose shape would otherwise be lost, keeping a margin for what the paths and the detector's
    timing add. Keeps the placement with the fewest poses below the margin (the first on ties)."""
    reps = {t: np.asarray(v, dtype=np.float64).reshape(12) * scale for t, v in representatives.items()}
    w = np.ones(len(line.tokens))
    best, best_bad = None, None
    for _ in range(rounds + 1):
        place = place_poses(line, offsets_m, positions_m, pose_weights=w, **kwargs)
        bad = readback_margins(place, offsets_m, line, reps) < margin_m
        if best is None or bad.sum() < best_bad:
            best, best_bad = place, int(bad.sum())
        if not bad.any():
            break
        w = np.where(bad, w * gain, w)
    return best


def pchip(x_knots: NDArray, y_knots: NDArray, x: NDArray) -> NDArray:
    """Monotone piecewise-cubic Hermite interpolation (Fritsch-Carlson) of ``y_knots`` (K,) or
    (K, D) at ``x_knots`` (K,), strictly increasing, evaluated at ``x`` (T,); held constant
    outside the knots. C1, and never overshoots between two knots (a CoM that walks forward
    between two poses never steps back)."""
    xk = np.asarray(x_knots, dtype=np.float64)
    yk = np.asarray(y_knots, dtype=np.float64)
    squeeze = yk.ndim == 1
    if squeeze:
        yk = yk[:, None]
    x = np.asarray(x, dtype=np.float64)
    if len(xk) == 1:
        out = np.repeat(yk, len(x), axis=0)
        return out[:, 0] if squeeze else out
    if np.any(np.diff(xk) <= 0):
        raise ConfigError("pchip: knots must be strictly increasing")
    h = np.diff(xk)[:, None]
    delta = np.diff(yk, axis=0) / h
    d = np.zeros_like(yk)
    if len(xk) > 2:
        w1 = 2 * h[1:] + h[:-1]
        w2 = h[1:] + 2 * h[:-1]
        same = (delta[:-1] * delta[1:]) > 0
        with np.errstate(divide="ignore", invalid="ignore"):
            harm = (w1 + w2) / (w1 / delta[:-1] + w2 / delta[1:])
        d[1:-1] = np.where(same, harm, 0.0)
    d[0], d[-1] = 0.0, 0.0  # at rest at the first and last knot
    xc = np.clip(x, xk[0], xk[-1])
    k = np.clip(np.searchsorted(xk, xc, side="right") - 1, 0, len(xk) - 2)
    s = ((xc - xk[k]) / h[k, 0])[:, None]
    hk = h[k]
    out = ((2 * s ** 3 - 3 * s ** 2 + 1) * yk[k] + (s ** 3 - 2 * s ** 2 + s) * hk * d[k]
           + (-2 * s ** 3 + 3 * s ** 2) * yk[k + 1] + (s ** 3 - s ** 2) * hk * d[k + 1])
    return out[:, 0] if squeeze else out


__all__ = ["Hold", "LATERAL_PRIOR", "Placement", "Timeline", "pchip", "place_for_readback", "place_poses", "READBACK_MARGIN_M", "readback_margins", "timeline"]
