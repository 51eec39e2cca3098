"""The Motion record every reader and the synthetic generator produce, and support surfaces.

World coordinates are metres, z up. The body frame per frame is ``R_world_body`` (T, 3, 3): its
columns are the body's x (forward), y (left) and z (up) axes expressed in the world frame, so a
world vector v is expressed in the body frame as ``R_world_body[t].T @ v``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

import numpy as np
from numpy.typing import NDArray

from motionlm.errors import InvalidRecordError, ShapeError

#: The end-effectors and the root point every Motion carries, in this order.
LIMBS: tuple[str, ...] = ("LF", "RF", "LH", "RH")
REQUIRED_POINTS: tuple[str, ...] = LIMBS + ("pelvis",)

#: Surface kinds and the limbs allowed to touch them (the contact detector's default).
SURFACE_KINDS: tuple[str, ...] = ("floor", "beam", "handrail", "table")


def _frozen(arr: NDArray) -> bool:
    """Whether no one can write to ``arr``'s data: it and every array it views are read-only."""
    a = arr
    while isinstance(a, np.ndarray):
        if a.flags.writeable:
            return False
        a = a.base
    return a is None or isinstance(a, bytes)


def _readonly(arr: NDArray) -> NDArray:
    """A read-only float64 array of ``arr``: a copy, unless ``arr`` is already float64 and frozen
    (read-only down to its base: a reader handing over what it built, e.g. views into one
    read-only block), which is kept as it is, so a large recording is not held twice."""
    if isinstance(arr, np.ndarray) and arr.dtype == np.float64 and _frozen(arr):
        return arr
    arr = np.array(arr, dtype=np.float64, copy=True)
    arr.flags.writeable = False
    return arr


def true_runs(mask: NDArray[np.bool_]) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Starts and (exclusive) ends of the runs of True in a (T,) bool track (contacts, force
    above a threshold, ...): the one run finder of the motion layer."""
    d = np.diff(np.concatenate(([0], np.asarray(mask, dtype=np.int8), [0])))
    return np.flatnonzero(d == 1), np.flatnonzero(d == -1)


def check_shape(arr: NDArray, shape: tuple[int | None, ...], *, name: str) -> None:
    """Raise ShapeError unless ``arr`` has ``shape`` (None matches any size)."""
    if arr.ndim != len(shape) or any(s is not None and s != a for s, a in zip(shape, arr.shape)):
        want = "(" + ", ".join("*" if s is None else str(s) for s in shape) + ")"
        raise ShapeError(f"{name}: expected shape {want}, got {tuple(arr.shape)}")


# --------------------------------------------------------------------------------------------
# Surfaces
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False, kw_only=True)
class Surface:
    """A support surface with a distance query.

    Three primitives cover the environments of the paper:
    - ``plane``: the floor, z = ``height_m`` everywhere;
    - ``box``: the top face of an axis-aligned box (table, beam): centre ``center_m`` (x, y of the
      face centre, z of the top face) and half extents ``half_extent_m`` (hx, hy) of the face;
    - ``segment``: a handrail, the segment from ``p0_m`` to ``p1_m`` with radius ``radius_m``.
    """

    name: str
    kind: str  # one of SURFACE_KINDS
    shape: str  # "plane" | "box" | "segment"
    height_m: float = 0.0
    center_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    half_extent_m: tuple[float, float] = (0.0, 0.0)
    p0_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    p1_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    radius_m: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in SURFACE_KINDS:
            raise InvalidRecordError(f"Surface {self.name!r}: kind must be one of {SURFACE_KINDS}, got {self.kind!r}")
        if self.shape not in ("plane", "box", "segment"):
            raise InvalidRecordError(f"Surface {self.name!r}: shape must be plane, box or segment, got {self.shape!r}")

    def distance_m(self, p_world_m: NDArray[np.float64]) -> NDArray[np.float64]:
        """Distance of points (..., 3) to the surface; for plane and box tops it is the height above
        the surface (negative below), plus the horizontal distance outside a box's face."""
        p = np.asarray(p_world_m, dtype=np.float64)
        if p.shape[-1] != 3:
            raise ShapeError(f"Surface.distance_m: expected (..., 3) points, got {p.shape}")
        if self.shape == "plane":
            return p[..., 2] - self.height_m
        if self.shape == "box":
            c = np.asarray(self.center_m)
            hx, hy = self.half_extent_m
            out_x = np.maximum(np.abs(p[..., 0] - c[0]) - hx, 0.0)
            out_y = np.maximum(np.abs(p[..., 1] - c[1]) - hy, 0.0)
            dz = p[..., 2] - c[2]
            outside = np.hypot(out_x, out_y)
            return np.where(outside > 0, np.hypot(outside, dz), dz)
        a = np.asarray(self.p0_m)
        b = np.asarray(self.p1_m)
        ab = b - a
        t = np.clip(((p - a) @ ab) / max(float(ab @ ab), 1e-12), 0.0, 1.0)
        closest = a + t[..., None] * ab
        return np.linalg.norm(p - closest, axis=-1) - self.radius_m

    def to_dict(self) -> dict:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}

    @classmethod
    def from_dict(cls, d: Mapping) -> "Surface":
        kw = dict(d)
        for key in ("center_m", "p0_m", "p1_m", "half_extent_m"):
            if key in kw:
                kw[key] = tuple(float(v) for v in kw[key])
        return cls(**kw)


def floor(height_m: float = 0.0) -> Surface:
    """The floor plane."""
    return Surface(name="floor", kind="floor", shape="plane", height_m=height_m)


# --------------------------------------------------------------------------------------------
# Motion
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False, kw_only=True)
class Skeleton:
    """A drawable skeleton: joint positions (T, J, 3) in world metres and each joint's parent (-1 root)."""

    names: tuple[str, ...]
    parents: tuple[int, ...]
    p_world_m: NDArray[np.float64]  # (T, J, 3)

    def __post_init__(self) -> None:
        object.__setattr__(self, "p_world_m", _readonly(self.p_world_m))
        check_shape(self.p_world_m, (None, len(self.names), 3), name="Skeleton.p_world_m")
        if len(self.parents) != len(self.names):
            raise InvalidRecordError("Skeleton: parents and names differ in length")


@dataclass(frozen=True, eq=False, kw_only=True)
class Motion:
    """One recording, in SI units, world frame z up.

    times_s: (T,) strictly increasing.
    points_world_m: name -> (T, 3); at least LF, RF (soles), LH, RH (hand centres), pelvis.
    com_world_m: (T, 3) whole-body centre of mass.
    R_world_body: (T, 3, 3) body frame (columns: forward, left, up in world coordinates).
    surfaces: the environment's support surfaces (the floor included).
    skeleton: optional full skeleton for drawing.
    contacts_truth: optional ground-truth contact tracks, limb -> (T,) bool (force plates,
        generator truth); None where unknown.
    meta: source, subject_height_m, subject_mass_kg, task, direction, frame_rate_hz, ...
    """

    times_s: NDArray[np.float64]
    points_world_m: Mapping[str, NDArray[np.float64]]
    com_world_m: NDArray[np.float64]
    R_world_body: NDArray[np.float64]
    surfaces: tuple[Surface, ...] = ()
    skeleton: Skeleton | None = None
    contacts_truth: Mapping[str, NDArray[np.bool_]] | None = None
    meta: Mapping[str, object] = field(default_factory=dict)

    def __post_init__(self) -> None:
        times = _readonly(self.times_s)
        check_shape(times, (None,), name="Motion.times_s")
        T = times.shape[0]
        if T < 2:
            raise InvalidRecordError(f"Motion needs at least 2 frames, got {T}")
        if not np.all(np.isfinite(times)) or np.any(np.diff(times) <= 0):
            raise InvalidRecordError("Motion.times_s must be finite and strictly increasing")
        object.__setattr__(self, "times_s", times)
        missing = [n for n in REQUIRED_POINTS if n not in self.points_world_m]
        if missing:
            raise InvalidRecordError(f"Motion.points_world_m lacks {missing}; required: {REQUIRED_POINTS}")
        pts = {}
        for name, arr in self.points_world_m.items():
            arr = _readonly(arr)
            check_shape(arr, (T, 3), name=f"Motion.points_world_m[{name!r}]")
            if not np.all(np.isfinite(arr)):
                raise InvalidRecordError(f"Motion.points_world_m[{name!r}] holds NaN or inf")
            pts[name] = arr
        object.__setattr__(self, "points_world_m", pts)
        com = _readonly(self.com_world_m)
        check_shape(com, (T, 3), name="Motion.com_world_m")
        object.__setattr__(self, "com_world_m", com)
        rot = _readonly(self.R_world_body)
        check_shape(rot, (T, 3, 3), name="Motion.R_world_body")
        object.__setattr__(self, "R_world_body", rot)
        object.__setattr__(self, "surfaces", tuple(self.surfaces))
        if self.contacts_truth is not None:
            truth = {}
            for limb, track in self.contacts_truth.items():
                track = np.array(track, dtype=bool, copy=True)
                check_shape(track, (T,), name=f"Motion.contacts_truth[{limb!r}]")
                track.flags.writeable = False
                truth[limb] = track
            object.__setattr__(self, "contacts_truth", truth)
        object.__setattr__(self, "meta", dict(self.meta))

    @property
    def n_frames(self) -> int:
        return int(self.times_s.shape[0])

    @property
    def frame_rate_hz(self) -> float:
        return float((self.n_frames - 1) / (self.times_s[-1] - self.times_s[0]))

    def end_effectors_body_m(self, t_index: NDArray[np.int64] | int | None = None) -> NDArray[np.float64]:
        """The 12-D shape vector: LF, RF, LH, RH relative to the pelvis, in the body frame.

        Returns (T, 12) (or (len(t_index), 12), or (12,) for an int index), ordered LF xyz, RF xyz,
        LH xyz, RH xyz.
        """
        idx = slice(None) if t_index is None else t_index
        pelvis = self.points_world_m["pelvis"][idx]
        R = self.R_world_body[idx]
        parts = []
        for limb in LIMBS:
            d_world = self.points_world_m[limb][idx] - pelvis
            parts.append(np.einsum("...ji,...j->...i", R, d_world))  # R^T d
        return np.concatenate(parts, axis=-1)
