"""Export Motion records as OpenSim TRC marker files, a JSON sidecar each, and an index.

Layout of the ``motions/`` folder written by :func:`export_motions` (other tools read it):

- ``index.csv``: one row per motion, columns ``motion_id,task,direction,trc,frame_rate_hz,subject_height_m``
  (``trc`` relative to ``motions/``; an empty field where the value is unknown, e.g. a real
  recording without task, direction or subject height).
- ``<motion_id>.trc``: OpenSim TRC text (``PathFileType 4``, tab-separated). The markers are,
  in this order: ``pelvis`` (the Motion's root point ``points_world_m["pelvis"]``) and every
  other skeleton joint by name (in the skeleton's order; a skeleton joint called ``pelvis`` is
  written as the root point, which the readers make equal to it), then the contact points
  ``LF, RF, LH, RH``, then ``com`` (``Motion.com_world_m``). A joint named like one of the fixed
  markers (``LF, RF, LH, RH, com``) is left out: the fixed one wins. Whitespace in joint names
  becomes ``_`` (many TRC parsers split on any whitespace).
- ``<motion_id>.json``: ``motion_id``, ``task``, ``direction``, ``surfaces`` (``Surface.to_dict``
  each, read back with ``Surface.from_dict``), ``contacts`` (limb -> ``[[t0_s, t1_s], ...]``,
  as given by the caller: the contact detector's intervals), plus ``source``, ``trc``,
  ``frame_rate_hz``, ``subject_height_m``, ``markers``, ``units`` and ``up_axis``.

Coordinates: the Motion record's world frame, **metres, z up** (``Units m``); the file is *not*
converted to OpenSim's y-up convention. To use it with an OpenSim model (y up), rotate the
markers -90 deg about x when loading (x_osim = x, y_osim = z, z_osim = -y), e.g. row by row with
``opensim.Rotation`` over the ``TimeSeriesTableVec3`` that ``opensim.TRCFileAdapter`` reads;
viewers that take an up axis should be told "Z up".
``motionlm.motion.read_motion(path)`` reads an exported file back with no options: the TRC
reader recognises the export's marker set and reads it z up (see
``motionlm.motion.readers.trc``). Precision: ``%.7f`` m (read-back within 1e-6 m) and
``%.6f`` s.

This module sits in the ``motionlm.motion`` layer: contacts come in as plain data
(limb -> intervals), never as segmentation objects.
"""

from __future__ import annotations

import io
import math
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Iterable, Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from motionlm._io import atomic_write_json, atomic_write_text
from motionlm.errors import ConfigError, InvalidRecordError, ShapeError
from motionlm.motion.record import LIMBS, Motion, true_runs

if TYPE_CHECKING:  # pragma: no cover  (pandas is imported where a table is built: not by the plan app)
    import pandas as pd

#: The columns of ``motions/index.csv``, in this order.
INDEX_COLUMNS: tuple[str, ...] = ("motion_id", "task", "direction", "trc", "frame_rate_hz", "subject_height_m")
#: Markers every export carries after the joints, in this order.
FIXED_MARKERS: tuple[str, ...] = LIMBS + ("com",)
#: The marker that carries the Motion's root point (first marker of every export).
ROOT_MARKER = "pelvis"
#: Metres are written with this format (read-back within 1e-6 m); times with TIME_FORMAT.
LENGTH_FORMAT = "%.7f"
TIME_FORMAT = "%.6f"
TIME_DECIMALS = 6
INDEX_FILE = "index.csv"

_ID_BAD_CHARS = re.compile(r"[^A-Za-z0-9_.-]+")


class ExportError(InvalidRecordError):
    """A motion cannot be exported as it stands (non-finite coordinate, ambiguous marker names)."""


# --------------------------------------------------------------------------------------------
# names and intervals
# --------------------------------------------------------------------------------------------


def _safe_id(text: str) -> str:
    """``text`` with runs of characters outside ``[A-Za-z0-9_.-]`` replaced by ``_``; no leading dots."""
    return _ID_BAD_CHARS.sub("_", text).strip("_").lstrip(".")


def motion_id_for(motion: Motion, index: int) -> str:
    """A file-name-safe id for a motion (characters ``[A-Za-z0-9_.-]`` only).

    In order of preference: ``meta["motion_id"]``; ``<task>_<trial:02d>`` for synthetic motions
    (meta ``task`` and ``trial``, e.g. ``walk_00``); the stem of ``meta["source"]`` for real
    files (``walking_medium01_motion395``); else ``motion_<index:03d>``. Not unique by itself:
    :func:`export_motions` de-duplicates ids within one export with a ``_2``, ``_3`` ... suffix.
    """
    meta = motion.meta
    candidates: list[str] = []
    if meta.get("motion_id"):
        candidates.append(str(meta["motion_id"]))
    task, trial = meta.get("task"), meta.get("trial")
    if task and trial is not None:
        try:
            candidates.append(f"{task}_{int(trial):02d}")
        except (TypeError, ValueError):
            candidates.append(f"{task}_{trial}")
    if meta.get("source"):
        candidates.append(Path(str(meta["source"])).stem)
    for c in candidates:
        safe = _safe_id(c)
        if safe:
            return safe
    return f"motion_{int(index):03d}"


def _unique_id(base: str, taken: set[str]) -> str:
    """``base`` or ``base_2``, ``base_3`` ... whichever is free; compared case-insensitively
    (``Walk_00.trc`` and ``walk_00.trc`` are one file on some file systems)."""
    cand, k = base, 2
    while cand.casefold() in taken:
        cand, k = f"{base}_{k}", k + 1
    taken.add(cand.casefold())
    return cand


def contact_intervals_s(times_s: NDArray[np.float64], tracks: Mapping[str, NDArray[np.bool_]]) -> dict[str, list[list[float]]]:
    """Per limb, each run of True frames as ``[time of its first frame, time of its last frame]`` (s).

    times_s: (T,); tracks: limb -> (T,) bool (e.g. ``ContactTracks.tracks`` or
    ``Motion.contacts_truth``). A single True frame gives ``[t, t]``. Lists, ready for JSON.
    """
    t = np.asarray(times_s, dtype=np.float64)
    if t.ndim != 1:
        raise ShapeError(f"contact_intervals_s: times_s must have shape (T,), got {t.shape}")
    out: dict[str, list[list[float]]] = {}
    for limb, track in tracks.items():
        tr = np.asarray(track, dtype=bool)
        if tr.shape != t.shape:
            raise ShapeError(f"contact_intervals_s: track {limb!r} has shape {tr.shape}; expected {t.shape} like times_s")
        starts, ends = true_runs(tr)
        out[str(limb)] = np.stack([t[starts], t[ends - 1]], axis=1).tolist()
    return out


def _check_contacts(contacts_s: Mapping[str, Sequence[Sequence[float]]], motion_id: str) -> dict[str, list[list[float]]]:
    if not isinstance(contacts_s, Mapping):
        raise ConfigError(f"motion {motion_id!r}: contacts_s must be a mapping limb -> [[t0_s, t1_s], ...], "
                          f"got {type(contacts_s).__name__}; build it with contact_intervals_s(times_s, tracks)")
    unknown = sorted(set(contacts_s) - set(LIMBS))
    missing = [limb for limb in LIMBS if limb not in contacts_s]
    if unknown or missing:
        raise ConfigError(f"motion {motion_id!r}: contacts_s must have exactly the limbs {list(LIMBS)} "
                          f"(pass [] for a limb never in contact); unknown {unknown}, missing {missing}")
    out: dict[str, list[list[float]]] = {}
    for limb in LIMBS:
        arr = np.asarray(contacts_s[limb], dtype=np.float64).reshape(-1, 2) if len(contacts_s[limb]) else np.zeros((0, 2))
        if arr.size and (not np.all(np.isfinite(arr)) or np.any(arr[:, 1] < arr[:, 0])):
            k = int(np.flatnonzero(~np.isfinite(arr).all(axis=1) | (arr[:, 1] < arr[:, 0]))[0])
            raise ConfigError(f"motion {motion_id!r}: contacts_s[{limb!r}][{k}] = {arr[k].tolist()}; "
                              "expected finite [t0_s, t1_s] with t0_s <= t1_s")
        out[limb] = arr.tolist()
    return out


# --------------------------------------------------------------------------------------------
# TRC
# --------------------------------------------------------------------------------------------


def _marker_name(joint: str) -> str:
    return re.sub(r"\s+", "_", joint.strip())


def trc_markers(motion: Motion, *, motion_id: str | None = None) -> dict[str, NDArray[np.float64]]:
    """The markers an export writes for ``motion``, in file order: name -> (T, 3) world metres.

    ``pelvis`` (the root point) and the skeleton's joints, then LF, RF, LH, RH, then com; see the
    module docstring. Raises ExportError where two joints map to one marker name.
    """
    who = motion_id or str(motion.meta.get("source", "<motion>"))
    markers: dict[str, NDArray[np.float64]] = {}
    skel = motion.skeleton
    names = [] if skel is None else [_marker_name(n) for n in skel.names]
    if ROOT_MARKER not in names:
        markers[ROOT_MARKER] = motion.points_world_m[ROOT_MARKER]
    for j, name in enumerate(names):
        if name in FIXED_MARKERS:
            continue  # the fixed marker of the same name wins
        if name == ROOT_MARKER:
            markers[name] = motion.points_world_m[ROOT_MARKER]
            continue
        if not name:
            raise ExportError(f"motion {who!r}: skeleton joint {j} has an empty name; expected a marker name")
        if name in markers:
            raise ExportError(f"motion {who!r}: skeleton joints {skel.names[j]!r} and another one both become marker "
                              f"{name!r}; expected unique joint names (whitespace is written as '_')")
        markers[name] = skel.p_world_m[:, j, :]
    for limb in LIMBS:
        markers[limb] = motion.points_world_m[limb]
    markers["com"] = motion.com_world_m
    return markers


def frame_rate_for(motion: Motion) -> float:
    """The frame rate written to the TRC header and the index: ``meta["frame_rate_hz"]`` where the
    reader recorded one, else from the times; rounded to 6 decimals (100.0, 59.94)."""
    rate = motion.meta.get("frame_rate_hz")
    try:
        rate = float(rate) if rate is not None else motion.frame_rate_hz
    except (TypeError, ValueError):
        rate = motion.frame_rate_hz
    if not math.isfinite(rate) or rate <= 0:
        rate = motion.frame_rate_hz
    return round(rate, 6)


def write_trc(motion: Motion, path: str | os.PathLike, *, motion_id: str | None = None) -> Path:
    """Write ``motion`` as an OpenSim TRC file (metres, **z up**, see the module docstring); atomic.

    motion_id: names the motion in error messages (default: the file's stem).
    Raises ExportError naming the motion, the marker and the frame for a NaN or inf coordinate
    (Motion rejects non-finite ``points_world_m``, but ``com_world_m`` and the skeleton's joints
    are not checked there), and for times that are not strictly increasing at 1e-6 s.
    """
    path = Path(path)
    who = motion_id or path.stem
    markers = trc_markers(motion, motion_id=who)
    names = list(markers)
    T = motion.n_frames
    xyz = np.stack([markers[n] for n in names], axis=1)  # (T, M, 3)
    bad = ~np.isfinite(xyz)
    if np.any(bad):
        t, k, c = (int(v[0]) for v in np.nonzero(bad))
        raise ExportError(f"motion {who!r}: marker {names[k]!r} has a non-finite {'xyz'[c]} ({xyz[t, k, c]}) at frame {t} "
                          f"(t = {motion.times_s[t]:.6f} s); expected finite coordinates (fill or drop that joint before exporting)")
    times = np.round(motion.times_s, TIME_DECIMALS)
    if np.any(np.diff(times) <= 0):
        k = int(np.flatnonzero(np.diff(times) <= 0)[0])
        raise ExportError(f"motion {who!r}: frames {k} and {k + 1} are less than 1e-6 s apart; "
                          "a TRC file needs strictly increasing times at 6 decimals")
    rate = frame_rate_for(motion)
    M = len(names)
    header = [
        f"PathFileType\t4\t(X/Y/Z)\t{path.name}",
        "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames",
        f"{rate!r}\t{rate!r}\t{T}\t{M}\tm\t{rate!r}\t1\t{T}",
        "Frame#\tTime\t" + "".join(f"{n}\t\t\t" for n in names),
        "\t\t" + "".join(f"X{i}\tY{i}\tZ{i}\t" for i in range(1, M + 1)),
        "",
    ]
    table = np.concatenate([np.arange(1, T + 1, dtype=np.float64)[:, None], motion.times_s[:, None], xyz.reshape(T, 3 * M)], axis=1)
    buf = io.StringIO()
    np.savetxt(buf, table, fmt=["%d", TIME_FORMAT] + [LENGTH_FORMAT] * (3 * M), delimiter="\t", newline="\n")
    return atomic_write_text(path, "\n".join(header) + "\n" + buf.getvalue())


# --------------------------------------------------------------------------------------------
# JSON sidecar and index
# --------------------------------------------------------------------------------------------


def _plain(value: Any) -> Any:
    """A meta value as plain JSON (None for what is unknown or not a scalar)."""
    if value is None:
        return None
    if isinstance(value, (np.floating, float)):
        return float(value) if math.isfinite(float(value)) else None
    if isinstance(value, (np.integer, int, str, bool)):
        return value.item() if isinstance(value, np.generic) else value
    return str(value)


def motion_record(motion: Motion, *, motion_id: str, contacts_s: Mapping[str, Sequence[Sequence[float]]]) -> dict[str, Any]:
    """The JSON sidecar's content (see the module docstring); contacts_s: limb -> [[t0_s, t1_s], ...]."""
    meta = motion.meta
    return {
        "motion_id": motion_id,
        "task": _plain(meta.get("task")),
        "direction": _plain(meta.get("direction")),
        "surfaces": [s.to_dict() for s in motion.surfaces],
        "contacts": _check_contacts(contacts_s, motion_id),
        "source": _plain(meta.get("source")),
        "trc": f"{motion_id}.trc",
        "frame_rate_hz": frame_rate_for(motion),
        "subject_height_m": _plain(meta.get("subject_height_m")),
        "markers": list(trc_markers(motion, motion_id=motion_id)),
        "units": "m",
        "up_axis": "z",
    }


def write_motion_json(motion: Motion, path: str | os.PathLike, *, motion_id: str,
                      contacts_s: Mapping[str, Sequence[Sequence[float]]]) -> Path:
    """Write the JSON sidecar of ``motion`` (atomic, sorted keys). contacts_s: limb -> [[t0_s, t1_s], ...]
    for every limb of LIMBS (``contact_intervals_s(tracks.times_s, tracks.tracks)``); raises
    ConfigError for a missing or unknown limb or a malformed interval."""
    return atomic_write_json(path, motion_record(motion, motion_id=motion_id, contacts_s=contacts_s))


def export_motions(items: Iterable[tuple[Motion, Mapping[str, Sequence[Sequence[float]]]]],
                   out_dir: str | os.PathLike) -> pd.DataFrame:
    """Export ``(motion, contacts_s)`` pairs into ``out_dir`` (the ``motions/`` folder).

    Writes ``<motion_id>.trc`` and ``<motion_id>.json`` per motion and then ``index.csv``, each
    atomically, and returns the index (columns INDEX_COLUMNS, one row per motion, None where
    unknown). Ids come from :func:`motion_id_for`, de-duplicated with ``_2``, ``_3`` ... suffixes.
    Files of earlier exports that this one does not name are left in place; ``index.csv`` lists
    exactly this export's motions.
    """
    import pandas as pd

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    taken: set[str] = set()
    rows = []
    for i, item in enumerate(items):
        try:
            motion, contacts_s = item
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"export_motions: item {i} must be a (motion, contacts_s) pair, got {type(item).__name__}") from exc
        if not isinstance(motion, Motion):
            raise ConfigError(f"export_motions: item {i}: expected a Motion first, got {type(motion).__name__}")
        mid = _unique_id(motion_id_for(motion, i), taken)
        record = motion_record(motion, motion_id=mid, contacts_s=contacts_s)  # validates before writing
        write_trc(motion, out / record["trc"], motion_id=mid)
        atomic_write_json(out / f"{mid}.json", record)
        rows.append({k: record[k] for k in INDEX_COLUMNS})
    index = pd.DataFrame(rows, columns=list(INDEX_COLUMNS))
    atomic_write_text(out / INDEX_FILE, index.to_csv(index=False, lineterminator="\n"))
    return index


def read_index(out_dir: str | os.PathLike) -> pd.DataFrame:
    """``index.csv`` of an export folder; the text columns as strings, empty fields as NaN.
    Raises InvalidRecordError unless the columns are exactly INDEX_COLUMNS."""
    import pandas as pd

    path = Path(out_dir) / INDEX_FILE
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no export index; expected the index.csv written by export_motions")
    frame = pd.read_csv(path, dtype={"motion_id": str, "task": str, "direction": str, "trc": str})
    if tuple(frame.columns) != INDEX_COLUMNS:
        raise InvalidRecordError(f"{path}: columns {list(frame.columns)}; expected exactly {list(INDEX_COLUMNS)}")
    return frame


# --------------------------------------------------------------------------------------------
# BVH
# --------------------------------------------------------------------------------------------

#: world (x forward, y left, z up) -> BVH file axes (y up): x_f = x, y_f = z, z_f = -y; the BVH
#: reader's ``up_axis="y"`` undoes it
_WORLD_TO_YUP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
#: a bone whose length varies more than this over the frames cannot be written as BVH
BVH_LENGTH_TOL_M = 1e-6
#: the length units write_bvh writes, in metres
BVH_UNITS_M = {"m": 1.0, "cm": 0.01}


def _min_rotation(a: NDArray, b: NDArray) -> NDArray:
    """(T, 3, 3) the smallest rotation taking unit vector ``a`` (3,) to each unit vector of ``b`` (T, 3)."""
    axis = np.cross(np.broadcast_to(a, b.shape), b)
    s = np.linalg.norm(axis, axis=1)
    c = np.clip(b @ a, -1.0, 1.0)
    k = np.where(s[:, None] > 1e-12, axis / np.maximum(s, 1e-12)[:, None], 0.0)
    flip = (s <= 1e-12) & (c < 0)  # opposite: half a turn about any axis normal to a
    if np.any(flip):
        normal = np.cross(a, [1.0, 0.0, 0.0] if abs(a[0]) < 0.9 else [0.0, 1.0, 0.0])
        k[flip] = normal / np.linalg.norm(normal)
    K = np.zeros((len(b), 3, 3))
    K[:, 0, 1], K[:, 0, 2], K[:, 1, 2] = -k[:, 2], k[:, 1], -k[:, 0]
    K[:, 1, 0], K[:, 2, 0], K[:, 2, 1] = k[:, 2], -k[:, 1], k[:, 0]
    angle = np.arctan2(s, c)[:, None, None]
    return np.eye(3)[None] + np.sin(angle) * K + (1.0 - np.cos(angle)) * (K @ K)


def _zxy_deg(R: NDArray) -> NDArray:
    """(T, 3) Z, X, Y euler angles (degrees) with R = Rz(a) @ Rx(b) @ Ry(c), R (T, 3, 3)."""
    b = np.arcsin(np.clip(R[:, 2, 1], -1.0, 1.0))
    a = np.arctan2(-R[:, 0, 1], R[:, 1, 1])
    c = np.arctan2(-R[:, 2, 0], R[:, 2, 2])
    return np.degrees(np.stack([a, b, c], axis=1))


@dataclass(eq=False)
class _BvhNode:
    name: str
    offset_m: NDArray  # (3,) world axes, rest pose
    R_world: NDArray  # (T, 3, 3)
    children: list["_BvhNode"]
    end_site_m: NDArray | None = None  # (3,) for a leaf


def write_bvh(motion: Motion, path: str | os.PathLike, *, units: str = "cm", motion_id: str | None = None) -> Path:
    """Write ``motion``'s skeleton as a BVH file (y up, lengths in ``units``: cm or m); atomic.

    The skeleton must have one root (the pelvis) and fixed bone lengths (within
    ``BVH_LENGTH_TOL_M``; raises ExportError naming the bone). Rest pose: the first frame's bone
    vectors (all rotations zero gives frame 0). The root has six channels (``Xposition Yposition
    Zposition Zrotation Xrotation Yrotation``: the pelvis position and the body frame
    ``R_world_body``); every other joint three rotations (ZXY, degrees): the smallest rotation
    that turns its bone from the rest direction to the frame's (the bones of this skeleton have no
    twist). The root and every joint with several children (the neck: head and shoulders) get a
    zero-offset joint ``<child>_base`` per child bone, so each bone turns on its own; a leaf ends
    in an ``End Site`` a tenth of its bone further along. ``read_bvh(path)`` (with a ``mapping``
    naming the joints) gives every joint back as ``joint/<name>`` within the 6 decimals written.
    """
    path = Path(path)
    who = motion_id or path.stem
    sk = motion.skeleton
    if sk is None:
        raise ExportError(f"motion {who!r}: no skeleton to write as BVH")
    if units not in BVH_UNITS_M:
        raise ConfigError(f"write_bvh: units must be one of {sorted(BVH_UNITS_M)}, got {units!r}")
    names, parents = list(sk.names), list(sk.parents)
    roots = [j for j, p in enumerate(parents) if p < 0]
    if len(roots) != 1:
        raise ExportError(f"motion {who!r}: a BVH skeleton needs exactly one root joint, got {[names[j] for j in roots]}")
    P = sk.p_world_m  # (T, J, 3)
    if not np.all(np.isfinite(P)):
        raise ExportError(f"motion {who!r}: the skeleton holds NaN or inf; a BVH file needs every joint in every frame")
    kids = {j: [c for c, p in enumerate(parents) if p == j] for j in range(len(names))}
    rest, bone_R = {}, {}
    for c, p in enumerate(parents):
        if p < 0:
            continue
        v = P[:, c] - P[:, p]
        length = np.linalg.norm(v, axis=1)
        if float(np.ptp(length)) > BVH_LENGTH_TOL_M:
            raise ExportError(f"motion {who!r}: bone {names[p]} -> {names[c]} changes length by {np.ptp(length):.3g} m "
                              f"over the frames; BVH needs fixed bone lengths (at most {BVH_LENGTH_TOL_M} m)")
        rest[c] = v[0]
        bone_R[c] = _min_rotation(v[0] / max(float(length[0]), 1e-12), v / np.maximum(length, 1e-12)[:, None])

    def expand(j: int, node: _BvhNode, split: bool) -> None:
        if not kids[j]:
            node.end_site_m = 0.1 * rest[j]
            return
        if len(kids[j]) == 1 and not split:
            c = kids[j][0]
            node.R_world = bone_R[c]  # j's own rotation turns its one bone
            child = _BvhNode(names[c], rest[c], node.R_world, [])
            node.children.append(child)
            expand(c, child, False)
            return
        for c in kids[j]:
            base = _BvhNode(f"{names[c]}_base", np.zeros(3), bone_R[c], [])
            child = _BvhNode(names[c], rest[c], bone_R[c], [])
            base.children.append(child)
            node.children.append(base)
            expand(c, child, False)

    root = roots[0]
    tree = _BvhNode(names[root], P[0, root], np.asarray(motion.R_world_body), [])
    expand(root, tree, True)
    scale = 1.0 / BVH_UNITS_M[units]
    A = _WORLD_TO_YUP
    lines = ["HIERARCHY"]
    columns = [np.einsum("ij,tj->ti", A, P[:, root]) * scale]

    def fmt(v: NDArray) -> str:
        return " ".join(f"{float(x):.6f}" for x in A @ np.asarray(v) * scale)

    def write(node: _BvhNode, R_parent: NDArray | None, depth: int) -> None:
        pad = "\t" * depth
        lines.append(f"{pad}{'ROOT' if R_parent is None else 'JOINT'} {node.name}")
        lines.append(f"{pad}{{")
        lines.append(f"{pad}\tOFFSET {fmt(node.offset_m)}")
        if R_parent is None:
            lines.append(f"{pad}\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation")
            R_local = node.R_world
        else:
            lines.append(f"{pad}\tCHANNELS 3 Zrotation Xrotation Yrotation")
            R_local = np.transpose(R_parent, (0, 2, 1)) @ node.R_world
        columns.append(_zxy_deg(A @ R_local @ A.T))
        for child in node.children:
            write(child, node.R_world, depth + 1)
        if node.end_site_m is not None:
            lines.extend([f"{pad}\tEnd Site", f"{pad}\t{{", f"{pad}\t\tOFFSET {fmt(node.end_site_m)}", f"{pad}\t}}"])
        lines.append(f"{pad}}}")

    write(tree, None, 0)
    frame_time = 1.0 / frame_rate_for(motion)
    lines += ["MOTION", f"Frames: {motion.n_frames}", f"Frame Time: {frame_time:.8f}"]
    table = np.concatenate(columns, axis=1)
    buf = io.StringIO()
    np.savetxt(buf, table, fmt="%.6f", delimiter=" ", newline="\n")
    return atomic_write_text(path, "\n".join(lines) + "\n" + buf.getvalue())


__all__ = [
    "INDEX_COLUMNS", "FIXED_MARKERS", "ExportError", "motion_id_for", "contact_intervals_s", "trc_markers",
    "frame_rate_for", "write_trc", "motion_record", "write_motion_json", "export_motions", "read_index", "write_bvh",
    "BVH_UNITS_M",
]
