"""Put a recording in the frame the contact detector expects: treadmill belt frame, level floor at z 0.

``normalise_motion(motion, cfg) -> Motion`` runs two steps and records both in ``meta``:

1. **Treadmill** (``cfg.treadmill``: ``"auto"`` | ``"off"`` | ``"on"``, or a given
   ``cfg.belt_velocity_m_s``). On a treadmill the pelvis does not advance while every foot in
   stance moves backwards with the belt at one constant horizontal velocity. *Stance samples* are
   the frames where a foot point (``LF``, ``RF`` and their ``LF/...`` points) is low (within
   ``stance_band_m`` of its own 25th height percentile) and moves little vertically (below
   ``stance_vertical_speed_m_s``). The belt velocity is the component-wise median of their
   horizontal velocities; ``"auto"`` calls the trial a treadmill trial where that velocity is
   faster than ``treadmill_min_belt_speed_m_s``, both feet agree on it within
   ``treadmill_feet_agreement_m_s``, at least half the stance samples move with it (within
   ``treadmill_feet_agreement_m_s``), and the pelvis's mean horizontal velocity (net displacement
   over duration) is slower than ``treadmill_max_pelvis_speed_m_s``. The motion is then expressed
   in the belt frame: ``p_belt = p_world - v_belt * (t - t0)`` for every point, the CoM and the
   skeleton (contacts truth and surfaces unchanged), which makes the trial an overground walk
   (the stance feet rest, the CoM advances as overground). A body frame that came from the
   walking direction (``meta["body_frame"] == "walking"``) is recomputed from the new pelvis path;
   heading frames from the hips are unchanged by a translation.
2. **Floor** (``cfg.floor``: ``"auto"`` | ``"off"``). The floor plane is fitted to the slow foot
   samples (speed below ``stance_speed_m_s`` in the belt frame) with one level per foot point
   (a heel marker rests lower than a toe marker) and a shared slope: z = g . (x, y) + c_k,
   trimmed least squares (samples farther than ``stance_band_m`` from their point's level are
   left out; it starts at each point's 10th height percentile, so a foot on a beam or a step does
   not lift the floor). A slope is only estimated along horizontal directions the samples span by
   at least ``min_tilt_span_m`` (a straight walk defines no sideways tilt). The floor's height is
   the lowest point level at the samples' horizontal centroid (markers rest above the floor, so
   it is an upper bound). Where the tilt exceeds ``tilt_tolerance_deg``, the motion is rotated
   rigidly (the minimal rotation taking the floor's normal to z, about the floor's centre point)
   so that the floor is level; where the height differs from the motion's floor surface by more
   than ``height_tolerance_m`` (the detector's own calibration absorbs less), it is also moved
   vertically so that the floor is z = 0. Moved are points, CoM, skeleton, body frames
   (re-levelled headings) and surfaces (the floor plane to height 0 when shifted; boxes and
   handrails with the motion, a box kept axis-aligned, which is exact enough for the small tilts
   corrected here). A tilt above ``max_tilt_deg`` is a ramp or stairs, not a mis-levelled floor:
   nothing is moved (``meta["floor"]["applied"]`` is False).
   With no slow foot samples the floor is not estimated.

Synthetic motions (exact soles on a level floor at z 0) come out unchanged: their estimate is
within the tolerances and no step applies (``tests/test_normalize.py``).

Metadata, written on every motion returned (the plausibility report reads it):
``meta["floor"] = {"height_m", "tilt_deg", "normal": [x, y, z], "estimated": bool, "applied": bool}``
(height, tilt and normal of the floor as found in the input, world frame after the belt step);
``meta["treadmill"] = {"detected": bool, "belt_velocity_m_s": [vx, vy, vz] or None, "given": bool}``;
``meta["units"]`` and ``meta["units_inferred"]`` as the reader wrote them (``"m"`` and False
where a motion carries none: records are SI).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Callable, Mapping

import numpy as np
from numpy.typing import NDArray

from motionlm.errors import ConfigError
from motionlm.motion.readers._common import heading_frame
from motionlm.motion.record import Motion, Skeleton, Surface

FLOOR_MODES = ("auto", "off")
TREADMILL_MODES = ("auto", "off", "on")


@dataclass(frozen=True, kw_only=True)
class NormaliseConfig:
    """Options of :func:`normalise_motion` (see the module docstring for the rules).

    floor: "auto" (estimate the floor plane and level it at z 0 where it is off) or "off".
    treadmill: "auto" (detect), "on" (a treadmill trial: estimate the belt velocity) or "off".
    belt_velocity_m_s: the belt surface's velocity (vx, vy, vz) in the world frame, m/s, e.g.
        (-1.1, 0, 0) for a subject walking towards +x; given, it is used instead of the estimate.
    height_tolerance_m: a floor this close to the motion's floor surface keeps its height (the
        contact detector's foot ``max_offset_m``: within it, its calibration absorbs a marker's
        resting height above the floor, which the estimate cannot tell from the floor's).
    tilt_tolerance_deg: a flatter floor is not rotated.
    max_tilt_deg: a steeper fitted floor is a ramp or stairs, and is not levelled.
    stance_speed_m_s: a foot point slower than this (belt frame) is a floor sample.
    stance_vertical_speed_m_s: a low foot point moving vertically slower than this is a treadmill
        stance sample.
    stance_band_m: floor samples lie within this of their point's level.
    min_tilt_span_m: a slope is fitted only along horizontal directions the floor samples span
        (5th to 95th percentile) by at least this.
    treadmill_min_belt_speed_m_s, treadmill_max_pelvis_speed_m_s, treadmill_feet_agreement_m_s:
        the detection thresholds.
    """

    floor: str = "auto"
    treadmill: str = "auto"
    belt_velocity_m_s: tuple[float, float, float] | None = None
    height_tolerance_m: float = 0.06
    tilt_tolerance_deg: float = 0.5
    max_tilt_deg: float = 5.0
    stance_speed_m_s: float = 0.3
    stance_vertical_speed_m_s: float = 0.15
    stance_band_m: float = 0.03
    min_tilt_span_m: float = 1.0
    treadmill_min_belt_speed_m_s: float = 0.3
    treadmill_max_pelvis_speed_m_s: float = 0.3
    treadmill_feet_agreement_m_s: float = 0.3

    def __post_init__(self) -> None:
        if self.floor not in FLOOR_MODES:
            raise ConfigError(f"NormaliseConfig.floor must be one of {FLOOR_MODES}, got {self.floor!r}")
        if self.treadmill not in TREADMILL_MODES:
            raise ConfigError(f"NormaliseConfig.treadmill must be one of {TREADMILL_MODES}, got {self.treadmill!r}")
        if self.belt_velocity_m_s is not None:
            v = tuple(float(x) for x in self.belt_velocity_m_s)
            if len(v) != 3 or not all(np.isfinite(v)):
                raise ConfigError(f"NormaliseConfig.belt_velocity_m_s must be 3 finite numbers (vx, vy, vz), got "
                                  f"{self.belt_velocity_m_s!r}")
            if self.treadmill == "off":
                raise ConfigError("NormaliseConfig: belt_velocity_m_s is given but treadmill is 'off'; "
                                  "set treadmill to 'on' or 'auto', or drop belt_velocity_m_s")
            object.__setattr__(self, "belt_velocity_m_s", v)
        for name in ("height_tolerance_m", "tilt_tolerance_deg", "max_tilt_deg", "stance_speed_m_s",
                     "stance_vertical_speed_m_s", "stance_band_m", "min_tilt_span_m", "treadmill_min_belt_speed_m_s",
                     "treadmill_max_pelvis_speed_m_s", "treadmill_feet_agreement_m_s"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0):
                raise ConfigError(f"NormaliseConfig.{name} must be a finite number >= 0, got {value!r}")

    @classmethod
    def from_dict(cls, d: Mapping | None) -> "NormaliseConfig":
        """Build from a plain mapping; a wrong type or an unknown key raises ConfigError naming it."""
        from motionlm._config import build

        return build(cls, d, where="normalise")


@dataclass(frozen=True, kw_only=True)
class FloorEstimate:
    """A floor plane fitted to the stance samples, in the frame of the motion it came from.

    height_m: the floor's height at ``center_m`` (x, y); normal: its unit normal (3,), z > 0;
    tilt_deg: the angle between the normal and z; n_samples: the samples the fit kept.
    """

    height_m: float
    normal: tuple[float, float, float]
    tilt_deg: float
    center_m: tuple[float, float]
    n_samples: int


def _foot_points(motion: Motion) -> list[str]:
    return [n for n in motion.points_world_m if n in ("LF", "RF") or n.startswith(("LF/", "RF/"))]


def _velocity_m_s(p: NDArray[np.float64], times_s: NDArray[np.float64]) -> NDArray[np.float64]:
    """(T, 3) central-difference velocity of a (T, 3) track."""
    return np.gradient(p, times_s, axis=0)


# --------------------------------------------------------------------------------------------
# Treadmill
# --------------------------------------------------------------------------------------------


def estimate_belt_velocity(motion: Motion, cfg: NormaliseConfig | None = None) -> tuple[NDArray[np.float64] | None, bool]:
    """(belt velocity (3,) m/s in the world frame or None where there are no stance samples,
    whether it looks like a treadmill trial), by the rule of the module docstring."""
    cfg = cfg or NormaliseConfig()
    t = motion.times_s
    per_foot: dict[str, list[NDArray]] = {"LF": [], "RF": []}
    for name in _foot_points(motion):
        p = motion.points_world_m[name]
        v = _velocity_m_s(p, t)
        low = (p[:, 2] < np.percentile(p[:, 2], 25) + cfg.stance_band_m) & (np.abs(v[:, 2]) < cfg.stance_vertical_speed_m_s)
        per_foot[name[:2]].append(v[low, :2])
    feet = {f: np.concatenate(vs) for f, vs in per_foot.items() if vs and sum(len(x) for x in vs)}
    if not feet:
        return None, False
    samples = np.concatenate(list(feet.values()))
    belt_xy = np.median(samples, axis=0)
    belt = np.array([belt_xy[0], belt_xy[1], 0.0])
    speed = float(np.linalg.norm(belt_xy))
    medians = [np.median(s, axis=0) for s in feet.values()]
    agree = len(medians) == 2 and float(np.linalg.norm(medians[0] - medians[1])) < cfg.treadmill_feet_agreement_m_s
    with_belt = float(np.mean(np.linalg.norm(samples - belt_xy, axis=1) < cfg.treadmill_feet_agreement_m_s))
    pelvis = motion.points_world_m["pelvis"]
    pelvis_speed = float(np.linalg.norm(pelvis[-1, :2] - pelvis[0, :2]) / (t[-1] - t[0]))
    detected = (speed > cfg.treadmill_min_belt_speed_m_s and agree and with_belt >= 0.5
                and pelvis_speed < cfg.treadmill_max_pelvis_speed_m_s)
    return belt, detected


def _moved(motion: Motion, move: Callable[[NDArray[np.float64]], NDArray[np.float64]], *,
           R: NDArray[np.float64] | None = None, surfaces: tuple[Surface, ...] | None = None,
           meta: Mapping) -> Motion:
    """``motion`` with ``move`` applied to every (T, ..., 3) position (points, CoM, skeleton), body
    frames ``R`` (default: unchanged) and ``surfaces`` (default: unchanged)."""
    sk = motion.skeleton
    skeleton = None if sk is None else Skeleton(names=sk.names, parents=sk.parents, p_world_m=move(sk.p_world_m))
    return dataclasses.replace(
        motion, points_world_m={n: move(p) for n, p in motion.points_world_m.items()}, com_world_m=move(motion.com_world_m),
        R_world_body=motion.R_world_body if R is None else R, skeleton=skeleton,
        surfaces=motion.surfaces if surfaces is None else surfaces, meta=dict(meta))


def _walking_frames(motion: Motion) -> NDArray[np.float64]:
    """Heading frames (T, 3, 3) of the pelvis's net horizontal displacement (the readers' "walking" frame)."""
    p = motion.points_world_m["pelvis"]
    return heading_frame(np.broadcast_to(p[-1] - p[0], (motion.n_frames, 3)))


def to_belt_frame(motion: Motion, belt_velocity_m_s: NDArray[np.float64]) -> Motion:
    """``motion`` in the frame moving with a treadmill belt of velocity (3,) m/s (world frame):
    p_belt = p_world - v * (t - t0). A "walking" body frame is recomputed from the new pelvis path."""
    v = np.asarray(belt_velocity_m_s, dtype=np.float64)
    shift = (motion.times_s - motion.times_s[0])[:, None] * v  # (T, 3)

    def move(p: NDArray[np.float64]) -> NDArray[np.float64]:
        return p - shift.reshape(shift.shape[:1] + (1,) * (p.ndim - 2) + (3,))

    out = _moved(motion, move, meta=motion.meta)
    if motion.meta.get("body_frame") == "walking":
        out = dataclasses.replace(out, R_world_body=_walking_frames(out))
    return out


# --------------------------------------------------------------------------------------------
# Floor
# --------------------------------------------------------------------------------------------


def estimate_floor(motion: Motion, cfg: NormaliseConfig | None = None) -> FloorEstimate | None:
    """The floor plane under the slow foot samples (module docstring), or None without any."""
    cfg = cfg or NormaliseConfig()
    xyz, point_of = [], []
    names = _foot_points(motion)
    for k, name in enumerate(names):
        p = motion.points_world_m[name]
        slow = np.linalg.norm(_velocity_m_s(p, motion.times_s), axis=1) < cfg.stance_speed_m_s
        xyz.append(p[slow])
        point_of.append(np.full(int(slow.sum()), k))
    if not xyz or sum(len(a) for a in xyz) < 3:
        return None
    xyz_all, k_all = np.concatenate(xyz), np.concatenate(point_of)
    K = len(names)
    level = np.array([np.percentile(a[:, 2], 10) if len(a) else np.nan for a in xyz])
    grad = np.zeros(2)
    keep = np.zeros(len(xyz_all), dtype=bool)
    for _ in range(8):
        resid = xyz_all[:, 2] - xyz_all[:, :2] @ grad - level[k_all]
        new_keep = np.abs(resid) < cfg.stance_band_m
        if np.array_equal(new_keep, keep) or new_keep.sum() < 3:
            keep = keep if new_keep.sum() < 3 else new_keep
            break
        keep = new_keep
        grad, level = _fit_plane(xyz_all[keep], k_all[keep], K, level, cfg.min_tilt_span_m)
    if keep.sum() < 3:
        return None
    center = xyz_all[keep, :2].mean(axis=0)
    used = np.unique(k_all[keep])
    height = float(np.min(level[used]) + center @ grad)
    normal = np.array([-grad[0], -grad[1], 1.0]) / np.sqrt(1.0 + grad @ grad)
    tilt = float(np.degrees(np.arccos(np.clip(normal[2], -1.0, 1.0))))
    return FloorEstimate(height_m=height, normal=tuple(float(x) for x in normal), tilt_deg=tilt,
                         center_m=(float(center[0]), float(center[1])), n_samples=int(keep.sum()))


def _fit_plane(xyz: NDArray, k: NDArray, K: int, level: NDArray, min_span_m: float) -> tuple[NDArray, NDArray]:
    """Least squares z = g . xy + c_k over the samples: g (2,) only along the principal horizontal
    directions the samples span by ``min_span_m`` (per-point centred), c (K,) (points without
    samples keep ``level``)."""
    xy = xyz[:, :2].copy()
    for j in np.unique(k):
        xy[k == j] -= xy[k == j].mean(axis=0)
    _, vecs = np.linalg.eigh(np.cov(xy.T) if len(xy) > 1 else np.eye(2))
    dirs = [u for u in vecs.T if np.ptp(np.percentile(xy @ u, [5, 95])) >= min_span_m]
    present = np.unique(k)
    onehot = (k[:, None] == present[None, :]).astype(np.float64)
    A = np.concatenate([np.stack([xyz[:, :2] @ u for u in dirs], axis=1) if dirs else np.zeros((len(xyz), 0)), onehot], axis=1)
    sol, *_ = np.linalg.lstsq(A, xyz[:, 2], rcond=None)
    grad = sum((s * u for s, u in zip(sol[: len(dirs)], dirs)), np.zeros(2))
    out = np.array(level, dtype=np.float64, copy=True)
    out[present] = sol[len(dirs):]
    return grad, out


def _rotation_to_z(normal: NDArray[np.float64]) -> NDArray[np.float64]:
    """The minimal rotation (3, 3) taking the unit vector ``normal`` to +z."""
    n = np.asarray(normal, dtype=np.float64)
    axis = np.cross(n, [0.0, 0.0, 1.0])
    s, c = np.linalg.norm(axis), float(n[2])
    if s < 1e-12:
        return np.eye(3)
    k = axis / s
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + s * K + (1.0 - c) * (K @ K)


def level_floor(motion: Motion, est: FloorEstimate, *, shift: bool = True) -> Motion:
    """``motion`` rotated about the floor's centre point so that the estimated floor is level and,
    with ``shift``, moved vertically so that it is z = 0 (then the floor surface is at 0 too);
    without, the centre point keeps its height (module docstring)."""
    R = _rotation_to_z(np.asarray(est.normal))
    c = np.array([est.center_m[0], est.center_m[1], est.height_m])
    target = np.array([est.center_m[0], est.center_m[1], 0.0 if shift else est.height_m])

    def move(p: NDArray[np.float64]) -> NDArray[np.float64]:
        return (p - c) @ R.T + target

    frames = np.einsum("ij,tjk->tik", R, motion.R_world_body)
    if np.allclose(motion.R_world_body[:, :, 2], [0.0, 0.0, 1.0]):  # heading frames stay headings
        frames = heading_frame(frames[:, :, 0])
    surfaces = []
    for s in motion.surfaces:
        if s.shape == "plane":
            moved = 0.0 if s.kind == "floor" and shift else float(move(np.array([*target[:2], s.height_m]))[2])
            surfaces.append(dataclasses.replace(s, height_m=moved))
        elif s.shape == "box":
            surfaces.append(dataclasses.replace(s, center_m=tuple(float(x) for x in move(np.asarray(s.center_m)))))
        else:
            surfaces.append(dataclasses.replace(s, p0_m=tuple(float(x) for x in move(np.asarray(s.p0_m))),
                                                p1_m=tuple(float(x) for x in move(np.asarray(s.p1_m)))))
    return _moved(motion, move, R=frames, surfaces=tuple(surfaces), meta=motion.meta)


# --------------------------------------------------------------------------------------------
# The step the prepare pipeline runs
# --------------------------------------------------------------------------------------------


def normalise_motion(motion: Motion, cfg: NormaliseConfig | Mapping | None = None) -> Motion:
    """``motion`` in the belt frame of a treadmill (where there is one) with its floor level at z 0,
    and ``meta["floor"]``, ``meta["treadmill"]``, ``meta["units"]``, ``meta["units_inferred"]``
    written (module docstring). Returns a new Motion; the input is unchanged.

    Good: normalise_motion(read_motion("walk.trc"), {"treadmill": "on", "belt_velocity_m_s": [-1.1, 0, 0]})
    """
    cfg = NormaliseConfig.from_dict(cfg) if not isinstance(cfg, NormaliseConfig) else cfg
    out = motion
    belt, detected, given = None, False, cfg.belt_velocity_m_s is not None
    if given:
        belt, detected = np.asarray(cfg.belt_velocity_m_s), True
    elif cfg.treadmill != "off":
        belt, detected = estimate_belt_velocity(motion, cfg)
        if cfg.treadmill == "on":
            if belt is None:
                raise ConfigError(f"{motion.meta.get('source', 'motion')}: treadmill='on' but no foot is low and "
                                  "still vertically in any frame to estimate the belt from; pass belt_velocity_m_s")
            detected = True
    if detected:
        out = to_belt_frame(out, belt)
    floor_meta = {"height_m": _floor_height(motion), "tilt_deg": 0.0, "normal": [0.0, 0.0, 1.0],
                  "estimated": False, "applied": False}
    if cfg.floor == "auto":
        est = estimate_floor(out, cfg)
        if est is not None:
            shift = abs(est.height_m - _floor_height(out)) > cfg.height_tolerance_m
            apply = (shift or est.tilt_deg > cfg.tilt_tolerance_deg) and est.tilt_deg <= cfg.max_tilt_deg
            floor_meta = {"height_m": est.height_m, "tilt_deg": est.tilt_deg, "normal": list(est.normal),
                          "estimated": True, "applied": bool(apply)}
            if apply:
                out = level_floor(out, est, shift=shift)
    meta = dict(out.meta)
    meta["floor"] = floor_meta
    meta["treadmill"] = {"detected": bool(detected), "belt_velocity_m_s": None if not detected else [float(x) for x in belt],
                         "given": bool(given)}
    meta.setdefault("units", "m")
    meta.setdefault("units_inferred", False)
    return dataclasses.replace(out, meta=meta)


def _floor_height(motion: Motion) -> float:
    """The height of the motion's floor plane (0 where it has none)."""
    return next((float(s.height_m) for s in motion.surfaces if s.kind == "floor" and s.shape == "plane"), 0.0)
