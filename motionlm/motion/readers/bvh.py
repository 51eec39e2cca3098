"""BVH motion capture files: any hierarchy, with a configurable mapping of joints to body points.

``HIERARCHY``: ``ROOT``/``JOINT`` name ``{ OFFSET x y z  CHANNELS n ... }`` and ``End Site``
blocks (named ``<parent>_End`` here); ``MOTION``: ``Frames: N``, ``Frame Time: dt``, then N rows
of the channel values in hierarchy order. A joint's pose is
``T_world_parent @ Trans(translation) @ R_c1 @ R_c2 @ R_c3`` with the rotation channels in the
order the file lists them (degrees). ``up_axis="y"`` (the BVH convention) is converted to z up
(x_w = x, y_w = -z, z_w = y).

Root offsets (``position_channels="absolute"``, the default): a position channel *is* the joint's
translation (the root's: its position in the file's world) and the OFFSET is that translation's
rest value, so an axis with a position channel takes the channel's value and an axis without one
keeps the OFFSET; a joint without position channels (every joint of most files) is translated by
its OFFSET. This is how the common tools read and write BVH: Blender's importer
(``io_anim_bvh/import_bvh.py``) poses a bone with ``Translation(channel - rest_head_local)`` on
top of its rest head, so the final position is exactly the channel; Blender's exporter writes the
rest head as OFFSET and the animated position into the channels; MotionBuilder-style files that
give every joint 6 channels write the bone vector itself into the position channels (adding it to
the OFFSET would double every bone). CMU's BVH conversions have a zero root OFFSET, where both
readings agree. ``position_channels="relative"`` adds the channels to the OFFSET (the literal
Biovision reading, for files whose channels are displacements from the rest pose).

Units: BVH files do not name their length unit. ``units="auto"`` (the default) infers it from the
rest pose (the OFFSETs, zero rotations: independent of the clip's poses) with
``_common.infer_length_unit``: the unit among mm, cm, dm, m, in, ft whose implied body extent is
human and nearest a typical adult's (``meta["units"]``, ``meta["units_inferred"] = True``); a
file whose size is human in no unit raises MotionFormatError. An explicit ``units`` is applied as
given (``meta["units_inferred"] = False``).

mapping: point name -> joint name. ``LF``, ``RF`` (soles; the ankle/foot joint by default),
``LH``, ``RH`` (hands), ``pelvis`` are required; any other key adds a point, e.g.
``{"LF/toe": "LeftToeBase"}``. Keys left out are taken from ``DEFAULT_CANDIDATES`` (common
Mixamo / CMU / Motionbuilder names). Every joint is also kept as ``joint/<name>``.
Body frame: the heading of the left-hip minus right-hip axis where both are found (or mapped as
``hip_L``/``hip_R``), else of the root's ``facing_axis`` (default ``+z``, the BVH convention).
CoM: bone midpoints weighted by bone length (a crude estimate; there are no masses in BVH).
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from typing import Mapping

import numpy as np
from numpy.typing import NDArray

from motionlm.errors import ConfigError
from motionlm.motion.readers._common import (
    ROT_BY_AXIS, body_extent, fail, frame_from_left, heading_frame, infer_length_unit, is_number, length_scale_m,
    read_text, readonly, resolve, yup_to_world,
)
from motionlm.motion.record import Motion, Skeleton, floor

DEFAULT_CANDIDATES: dict[str, tuple[str, ...]] = {
    "pelvis": ("Hips", "hip", "Hip", "pelvis", "Pelvis", "Root", "root"),
    "LF": ("LeftFoot", "LeftAnkle", "lFoot", "L_Ankle", "LeftToeBase"),
    "RF": ("RightFoot", "RightAnkle", "rFoot", "R_Ankle", "RightToeBase"),
    "LF/toe": ("LeftToeBase", "LeftToe", "lToe", "L_Toe", "LeftToe_End", "LeftFoot_End"),
    "RF/toe": ("RightToeBase", "RightToe", "rToe", "R_Toe", "RightToe_End", "RightFoot_End"),
    "LH": ("LeftHand", "LeftWrist", "lHand", "L_Wrist"),
    "RH": ("RightHand", "RightWrist", "rHand", "R_Wrist"),
    "hip_L": ("LeftUpLeg", "LeftHip", "lThigh", "L_Hip", "LeftThigh"),
    "hip_R": ("RightUpLeg", "RightHip", "rThigh", "R_Hip", "RightThigh"),
}
REQUIRED = ("LF", "RF", "LH", "RH", "pelvis")
_CHANNELS = ("Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation")


@dataclass(frozen=True, kw_only=True)
class BvhJoint:
    name: str
    parent: int
    offset: tuple[float, float, float]  # file units
    channels: tuple[str, ...]
    line: int


@dataclass(frozen=True, eq=False, kw_only=True)
class BvhData:
    """A parsed BVH: joints in file order (parents first), frame_time_s, values (T, C) in file units/degrees."""

    joints: tuple[BvhJoint, ...]
    frame_time_s: float
    values: NDArray[np.float64]


class _Tokens:
    def __init__(self, path, text: str) -> None:
        self.path = path
        self.toks: list[tuple[str, int]] = []
        self.lines = text.splitlines()
        self.i = 0

    def tokenize_until_motion(self) -> int:
        for ln, line in enumerate(self.lines, start=1):
            words = line.split()
            if words and words[0] == "MOTION":
                self.toks.append(("MOTION", ln))
                return ln
            self.toks.extend((w, ln) for w in words)
        return -1

    def next(self, what: str) -> tuple[str, int]:
        if self.i >= len(self.toks):
            last = self.toks[-1][1] if self.toks else 1
            raise fail(self.path, f"line {last}", f"file ends inside HIERARCHY; expected {what}; is it truncated?")
        t = self.toks[self.i]
        self.i += 1
        return t

    def expect(self, word: str) -> int:
        t, ln = self.next(repr(word))
        if t != word:
            raise fail(self.path, f"line {ln}", f"expected {word!r}, got {t!r}")
        return ln

    def number(self, what: str) -> float:
        t, ln = self.next(what)
        try:
            v = float(t)
        except ValueError as exc:
            raise fail(self.path, f"line {ln}", f"expected a number ({what}), got {t!r}", cause=exc) from exc
        if not np.isfinite(v):
            raise fail(self.path, f"line {ln}", f"{what} is {t!r}; expected a finite number")
        return v


def read_bvh_data(path: str | os.PathLike) -> BvhData:
    """Parse a BVH file; MotionFormatError names the line and what was expected."""
    path = resolve(path)
    tk = _Tokens(path, read_text(path, "a BVH file"))
    motion_line = tk.tokenize_until_motion()
    tk.expect("HIERARCHY")
    joints: list[BvhJoint] = []
    names: set[str] = set()

    def parse_joint(kind_line: int, name: str, parent: int, is_end: bool) -> None:
        tk.expect("{")
        tk.expect("OFFSET")
        off = tuple(tk.number("OFFSET component") for _ in range(3))
        chans: tuple[str, ...] = ()
        idx = len(joints)
        if not is_end:
            t, ln = tk.next("CHANNELS")
            if t != "CHANNELS":
                raise fail(path, f"line {ln}", f"joint {name!r}: expected CHANNELS after OFFSET, got {t!r}")
            n = tk.number("channel count")
            if n != int(n) or not 0 <= n <= 6:
                raise fail(path, f"line {ln}", f"joint {name!r}: channel count must be 0..6, got {n}")
            cs = []
            for _ in range(int(n)):
                c, cl = tk.next("a channel name")
                if c not in _CHANNELS:
                    raise fail(path, f"line {cl}", f"joint {name!r}: unknown channel {c!r}; expected one of {_CHANNELS}")
                cs.append(c)
            chans = tuple(cs)
        if name in names:
            raise fail(path, f"line {kind_line}", f"duplicate joint name {name!r}")
        names.add(name)
        joints.append(BvhJoint(name=name, parent=parent, offset=off, channels=chans, line=kind_line))
        while True:
            t, ln = tk.next("JOINT, End Site or '}'")
            if t == "}":
                return
            if is_end:
                raise fail(path, f"line {ln}", f"End Site of {joints[parent].name!r}: expected '}}', got {t!r}")
            if t == "JOINT":
                jn, _ = tk.next("a joint name")
                parse_joint(ln, jn, idx, False)
            elif t == "End":
                tk.expect("Site")
                parse_joint(ln, f"{name}_End", idx, True)
            else:
                raise fail(path, f"line {ln}", f"joint {name!r}: expected JOINT, End Site or '}}', got {t!r}")

    t, ln = tk.next("ROOT")
    if t != "ROOT":
        raise fail(path, f"line {ln}", f"expected ROOT, got {t!r}")
    rn, _ = tk.next("the root's name")
    parse_joint(ln, rn, -1, False)
    t, ln = tk.next("MOTION")
    if t != "MOTION":
        raise fail(path, f"line {ln}", f"expected MOTION after the hierarchy, got {t!r} (a second ROOT is not supported)")
    lines = tk.lines
    i = motion_line  # 0-based index of the line after MOTION
    def header(prefix: str, idx: int) -> tuple[float, int]:
        while idx < len(lines) and not lines[idx].strip():
            idx += 1
        if idx >= len(lines) or not lines[idx].strip().startswith(prefix):
            raise fail(path, f"line {min(idx, len(lines) - 1) + 1}", f"expected '{prefix} ...' after MOTION")
        raw = lines[idx].strip()[len(prefix):].strip()
        try:
            return float(raw), idx + 1
        except ValueError as exc:
            raise fail(path, f"line {idx + 1}", f"{prefix} must be followed by a number, got {raw!r}", cause=exc) from exc
    n_frames, i = header("Frames:", i)
    dt, i = header("Frame Time:", i)
    if n_frames != int(n_frames) or n_frames < 2:
        raise fail(path, f"line {i - 1}", f"Frames must be an integer >= 2, got {n_frames}")
    if not dt > 0:
        raise fail(path, f"line {i}", f"Frame Time must be > 0 s, got {dt}")
    n_ch = sum(len(j.channels) for j in joints)
    rows = []
    for k in range(i, len(lines)):
        w = lines[k].split()
        if not w:
            continue
        if len(w) != n_ch:
            raise fail(path, f"line {k + 1}", f"frame {len(rows)}: expected {n_ch} channel values (the hierarchy's channels), got {len(w)}")
        try:
            row = [float(v) for v in w]
        except ValueError as exc:
            bad = next(v for v in w if not is_number(v))
            raise fail(path, f"line {k + 1}", f"frame {len(rows)}: expected numbers, got {bad!r}", cause=exc) from exc
        if not np.all(np.isfinite(row)):
            raise fail(path, f"line {k + 1}", f"frame {len(rows)}: NaN or inf; expected finite numbers")
        rows.append(row)
    if len(rows) != int(n_frames):
        raise fail(path, f"line {len(lines)}", f"'Frames: {int(n_frames)}' but the file holds {len(rows)} frame rows; is it truncated?")
    values = readonly(np.asarray(rows, dtype=np.float64).reshape(len(rows), n_ch))
    return BvhData(joints=tuple(joints), frame_time_s=dt, values=values)


POSITION_CHANNELS = ("absolute", "relative")


def bvh_forward_kinematics(data: BvhData, *, position_channels: str = "absolute") -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Joint positions (T, J, 3) in file units and rotations (T, J, 3, 3), file axes; vectorised over frames.

    position_channels: "absolute" (a position channel is the joint's translation from its parent,
    the root's is its position in the file's world; the OFFSET is only the rest value of that
    translation and is replaced) or "relative" (added to the OFFSET); see the module docstring.
    """
    if position_channels not in POSITION_CHANNELS:
        raise ConfigError(f"position_channels must be one of {POSITION_CHANNELS}, got {position_channels!r}")
    T = data.values.shape[0]
    J = len(data.joints)
    pos = np.empty((T, J, 3))
    rot = np.empty((T, J, 3, 3))
    c = 0
    for j, jt in enumerate(data.joints):
        trans = np.broadcast_to(np.asarray(jt.offset), (T, 3)).copy()
        R = np.broadcast_to(np.eye(3), (T, 3, 3)).copy()
        for ch in jt.channels:
            v = data.values[:, c]
            c += 1
            axis = ch[0].lower()
            if ch.endswith("position"):
                k = "xyz".index(axis)
                trans[:, k] = v if position_channels == "absolute" else trans[:, k] + v
            else:
                R = R @ ROT_BY_AXIS[axis](np.deg2rad(v))
        if jt.parent < 0:
            pos[:, j] = trans
            rot[:, j] = R
        else:
            Rp = rot[:, jt.parent]
            pos[:, j] = pos[:, jt.parent] + np.einsum("tij,tj->ti", Rp, trans)
            rot[:, j] = Rp @ R
    return pos, rot


def read_bvh(
    path: str | os.PathLike,
    *,
    mapping: Mapping[str, str] | None = None,
    units: str = "auto",
    up_axis: str = "y",
    facing_axis: str | None = None,
    floor_height_m: float = 0.0,
    position_channels: str = "absolute",
) -> Motion:
    """A BVH file as a Motion; see the module docstring for the mapping, units, root offset and frames.

    units: "auto" (inferred from the rest pose's size; ``meta["units_inferred"]`` is True) or a
    unit of ``LENGTH_UNITS_M`` ("cm", "in", "m", ...). position_channels: "absolute" (default,
    as Blender and MotionBuilder read them) or "relative" (added to the OFFSET).
    """
    path = resolve(path)
    if up_axis not in ("y", "z"):
        raise ConfigError(f"up_axis must be 'y' or 'z', got {up_axis!r}")
    if position_channels not in POSITION_CHANNELS:
        raise ConfigError(f"position_channels must be one of {POSITION_CHANNELS}, got {position_channels!r}")
    if units != "auto":
        length_scale_m(path, units, "option units")
        units = units.strip().lower()
    data = read_bvh_data(path)
    names = [j.name for j in data.joints]
    chosen: dict[str, str] = {}
    for key, cands in DEFAULT_CANDIDATES.items():
        hit = next((c for c in cands if c in names), None)
        if hit is not None:
            chosen[key] = hit
    for key, joint in (mapping or {}).items():
        if joint not in names:
            raise fail(path, "HIERARCHY", f"mapping[{key!r}] = {joint!r} is not a joint of this file; joints: {names}")
        chosen[key] = joint
    missing = [k for k in REQUIRED if k not in chosen]
    if missing:
        raise fail(path, "HIERARCHY", f"no joint for {missing}; pass mapping={{point: joint}} using the file's joints {names}")
    if units == "auto":
        rest = BvhData(joints=data.joints, frame_time_s=data.frame_time_s, values=np.zeros((1, data.values.shape[1])))
        units = infer_length_unit(body_extent(bvh_forward_kinematics(rest, position_channels="relative")[0]),
                                  path=path, what="the rest pose (OFFSETs)")
        inferred = True
    else:
        inferred = False
    scale = length_scale_m(path, units, "option units")
    pos, rot = bvh_forward_kinematics(data, position_channels=position_channels)
    pos = pos * scale
    if up_axis == "y":
        pos = yup_to_world(pos)
        to_world = yup_to_world
    else:
        to_world = lambda v: v  # noqa: E731
    T = pos.shape[0]
    times = np.arange(T) * data.frame_time_s
    pts = {key: pos[:, names.index(j)] for key, j in chosen.items() if not key.startswith("hip_")}
    for j, n in enumerate(names):
        pts[f"joint/{n}"] = pos[:, j]
    if facing_axis is None and "hip_L" in chosen and "hip_R" in chosen:
        R = frame_from_left(pos[:, names.index(chosen["hip_L"])] - pos[:, names.index(chosen["hip_R"])])
        frame_how = f"hips {chosen['hip_L']} - {chosen['hip_R']}"
    else:
        ax = facing_axis or "+z"
        m = re.fullmatch(r"([+-])([xyz])", ax)
        if not m:
            raise ConfigError(f"facing_axis must be one of +x, -x, +y, -y, +z, -z; got {ax!r}")
        v = np.zeros(3)
        v["xyz".index(m.group(2))] = 1.0 if m.group(1) == "+" else -1.0
        root = names.index(chosen["pelvis"])
        R = heading_frame(to_world(np.einsum("tij,j->ti", rot[:, root], v)))
        frame_how = f"root {chosen['pelvis']} axis {ax}"
    parents = [j.parent for j in data.joints]
    bones = [(j, p) for j, p in enumerate(parents) if p >= 0]
    if bones:
        mids = np.stack([0.5 * (pos[:, j] + pos[:, p]) for j, p in bones], axis=1)  # (T, B, 3)
        lens = np.array([np.linalg.norm(np.asarray(data.joints[j].offset)) for j, _ in bones]) + 1e-9
        com = np.einsum("tbi,b->ti", mids, lens) / lens.sum()
    else:
        com = pts["pelvis"].copy()
    skeleton = Skeleton(names=tuple(names), parents=tuple(parents), p_world_m=pos)
    meta = {"source": str(path), "format": "bvh", "frame_rate_hz": 1.0 / data.frame_time_s, "mapping": chosen,
            "units_in_file": units, "units": units, "units_inferred": inferred, "position_channels": position_channels,
            "up_axis": up_axis, "body_frame": frame_how, "subject_height_m": None,
            "com_method": "bone midpoints weighted by bone length (crude)"}
    return Motion(times_s=times, points_world_m=pts, com_world_m=com, R_world_body=R, surfaces=(floor(floor_height_m),),
                  skeleton=skeleton, meta=meta)


def sniff(head: str) -> bool:
    return head.lstrip().startswith("HIERARCHY")
