"""Helpers shared by the readers: error wording, rotations, body frames, the segment-mass CoM
(:func:`winter_com`, from :mod:`motionlm.motion.com`).

Every reader converts to SI units and the world frame (metres, z up) here, at the edge; nothing
after the readers knows about millimetres or y-up files.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from motionlm.errors import MotionFormatError
from motionlm.motion.com import WINTER_SEGMENTS, winter_com  # noqa: F401 - the readers' CoM, shared with the generator

MM_PER_M = 1000.0
LENGTH_UNITS_M: dict[str, float] = {"mm": 1e-3, "cm": 1e-2, "dm": 0.1, "m": 1.0, "in": 0.0254, "ft": 0.3048}

#: Unit inference (:func:`infer_length_unit`): the body extent (:func:`body_extent`) of a typical
#: adult, and the range of extents a human recording can have (a small child to a tall adult with
#: raised arms). The nearest candidate units differ by 2.54x (cm, in), so the estimate may be off by
#: a factor 1.5 either way and still pick the right unit.
TYPICAL_BODY_EXTENT_M = 1.7
PLAUSIBLE_BODY_EXTENT_M: tuple[float, float] = (0.6, 3.0)

#: A y-up file (OpenSim, BVH, DeepMimic) to the world frame: x_w = x, y_w = -z, z_w = y.
R_WORLD_YUP: NDArray[np.float64] = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])


def fail(path: str | os.PathLike, where: str | None, message: str, *, cause: BaseException | None = None) -> MotionFormatError:
    """A MotionFormatError that names the file and the place in it (line or element)."""
    loc = f"{path}" if where is None else f"{path}: {where}"
    err = MotionFormatError(f"{loc}: {message}")
    if cause is not None:
        err.__cause__ = cause
    return err


def length_scale_m(path: str | os.PathLike, units: str, where: str) -> float:
    """Metres per file length unit; unknown unit names raise MotionFormatError."""
    key = units.strip().lower()
    if key not in LENGTH_UNITS_M:
        raise fail(path, where, f"unknown length unit {units!r}; expected one of {sorted(LENGTH_UNITS_M)}")
    return LENGTH_UNITS_M[key]


def body_extent(p: NDArray[np.float64]) -> float:
    """A pose-robust size of a body, in the points' own units: the 95th percentile over frames of
    each frame's largest distance between two of its points (joints or markers).

    p: (T, P, 3) (or (P, 3) for one pose, e.g. a BVH rest pose); NaN points (marker gaps) are
    ignored. A standing or lying adult measures about its height; a clip that crouches throughout
    measures less (about 0.7x), which :func:`infer_length_unit` tolerates.
    """
    p = np.asarray(p, dtype=np.float64)
    if p.ndim == 2:
        p = p[None]
    extents = []
    for frame in p:
        pts = frame[np.all(np.isfinite(frame), axis=1)]
        if len(pts) >= 2:
            extents.append(float(np.max(np.linalg.norm(pts[:, None, :] - pts[None, :, :], axis=-1))))
    return float(np.percentile(extents, 95)) if extents else 0.0


def infer_length_unit(extent: float, *, path: str | os.PathLike, what: str = "the body") -> str:
    """The length unit of a file that does not name one, from the body's size in file units.

    extent: :func:`body_extent` of the body in file units. Returns the unit of
    ``LENGTH_UNITS_M`` whose implied extent in metres is nearest to ``TYPICAL_BODY_EXTENT_M`` in
    log scale, among those inside ``PLAUSIBLE_BODY_EXTENT_M``.
    Raises MotionFormatError (naming the file and the sizes each unit implies) where no unit
    gives a human size: a wrong unit that runs is worse than a crash.

    Good: infer_length_unit(body_extent(rest_pose), path=p)   # 67 -> "in" (1.70 m)
    """
    fits = {u: extent * s for u, s in LENGTH_UNITS_M.items()
            if PLAUSIBLE_BODY_EXTENT_M[0] <= extent * s <= PLAUSIBLE_BODY_EXTENT_M[1]}
    if not np.isfinite(extent) or extent <= 0 or not fits:
        implied = ", ".join(f"{u}: {extent * s:.3g} m" for u, s in LENGTH_UNITS_M.items())
        raise fail(path, None, f"cannot infer the length unit: {what} measures {extent:.6g} file units, which is no "
                               f"human size in any unit ({implied}; plausible {PLAUSIBLE_BODY_EXTENT_M[0]}-"
                               f"{PLAUSIBLE_BODY_EXTENT_M[1]} m); pass units= explicitly")
    return min(fits, key=lambda u: abs(np.log(fits[u] / TYPICAL_BODY_EXTENT_M)))


def yup_to_world(p: NDArray[np.float64]) -> NDArray[np.float64]:
    """(..., 3) points of a y-up file to the z-up world frame (x_w = x, y_w = -z, z_w = y)."""
    return np.stack([p[..., 0], -p[..., 2], p[..., 1]], axis=-1)


def rot_x(a: NDArray[np.float64]) -> NDArray[np.float64]:
    """(...,) angles in rad -> (..., 3, 3) rotations about x."""
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack([o, z, z, z, c, -s, z, s, c], axis=-1).reshape(np.shape(a) + (3, 3))


def rot_y(a: NDArray[np.float64]) -> NDArray[np.float64]:
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack([c, z, s, z, o, z, -s, z, c], axis=-1).reshape(np.shape(a) + (3, 3))


def rot_z(a: NDArray[np.float64]) -> NDArray[np.float64]:
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack([c, -s, z, s, c, z, z, z, o], axis=-1).reshape(np.shape(a) + (3, 3))


ROT_BY_AXIS = {"x": rot_x, "y": rot_y, "z": rot_z}


def rot_axis_angle(axis: NDArray[np.float64], angle_rad: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rodrigues: a unit axis (3,) and (T,) angles -> (T, 3, 3)."""
    k = np.asarray(axis, dtype=np.float64)
    k = k / np.linalg.norm(k)
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    a = np.asarray(angle_rad, dtype=np.float64)[..., None, None]
    return np.eye(3) + np.sin(a) * K + (1.0 - np.cos(a)) * (K @ K)


def quat_wxyz_to_matrix(q: NDArray[np.float64]) -> NDArray[np.float64]:
    """(..., 4) quaternions (w, x, y, z), normalised here -> (..., 3, 3)."""
    q = np.asarray(q, dtype=np.float64)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return np.stack(
        [
            1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
            2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
            2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y),
        ],
        axis=-1,
    ).reshape(q.shape[:-1] + (3, 3))


def heading_frame(forward_world: NDArray[np.float64], fallback_world: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
    """Body frames (T, 3, 3) from a per-frame forward direction (T, 3): columns forward, left, up.

    The frame is the heading only: up is the world z axis and forward the horizontal part of
    ``forward_world``. Where that is shorter than 0.3 (the body faces up or down, e.g. lying
    prone), the horizontal part of ``fallback_world`` is used; frames where both vanish take the
    nearest valid heading.
    """
    f = np.array(forward_world, dtype=np.float64, copy=True)
    f[:, 2] = 0.0
    n = np.linalg.norm(f, axis=1)
    if fallback_world is not None:
        g = np.array(fallback_world, dtype=np.float64, copy=True)
        g[:, 2] = 0.0
        gn = np.linalg.norm(g, axis=1)
        use = (n < 0.3) & (gn > n)
        f[use], n[use] = g[use], gn[use]
    ok = n > 1e-9
    if not np.any(ok):
        f[:] = (1.0, 0.0, 0.0)
        n[:] = 1.0
    elif not np.all(ok):
        idx = np.flatnonzero(ok)
        nearest = idx[np.clip(np.searchsorted(idx, np.arange(len(f))), 0, len(idx) - 1)]
        f[~ok], n[~ok] = f[nearest[~ok]], n[nearest[~ok]]
    f = f / n[:, None]
    up = np.broadcast_to(np.array([0.0, 0.0, 1.0]), f.shape)
    left = np.cross(up, f)
    return np.stack([f, left, up], axis=-1)


def frame_from_left(left_world: NDArray[np.float64]) -> NDArray[np.float64]:
    """Heading frames (T, 3, 3) from a per-frame left direction (e.g. left hip - right hip)."""
    up = np.array([0.0, 0.0, 1.0])
    forward = np.cross(left_world, up)
    return heading_frame(forward)


def readonly(arr: NDArray) -> NDArray:
    """A read-only copy of an array (records never share writeable buffers)."""
    out = np.array(arr, copy=True)
    out.flags.writeable = False
    return out


def resolve(path: str | os.PathLike) -> Path:
    p = Path(path)
    if not p.exists():
        raise FileNotFoundError(f"{p}: no such motion file")
    return p


def is_number(v: str) -> bool:
    """Whether ``float(v)`` accepts the string (to name the bad field after a failed conversion)."""
    try:
        float(v)
        return True
    except ValueError:
        return False


def read_text(path: Path, expected: str) -> str:
    """The UTF-8 text of a file (a leading BOM dropped); a file that is not UTF-8 raises
    MotionFormatError "not a UTF-8 text file; expected <expected>"."""
    try:
        return path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as exc:
        raise fail(path, None, f"not a UTF-8 text file; expected {expected}", cause=exc) from exc


def read_xml(path: Path, root_tag: str, *, malformed_hint: str, root_hint: str = ""):
    """The root element of an XML file, parsed without entity expansion or network access.

    Malformed XML raises MotionFormatError "malformed XML (<msg>); <malformed_hint>" at its line;
    a root other than ``<root_tag>`` raises "root element is <x>; expected <root_tag><root_hint>".
    """
    from lxml import etree

    try:
        root = etree.parse(str(path), etree.XMLParser(resolve_entities=False, no_network=True)).getroot()
    except etree.XMLSyntaxError as exc:
        raise fail(path, f"line {exc.lineno}", f"malformed XML ({exc.msg}); {malformed_hint}", cause=exc) from exc
    if root.tag != root_tag:
        raise fail(path, f"line {root.sourceline}", f"root element is <{root.tag}>; expected <{root_tag}>{root_hint}")
    return root
