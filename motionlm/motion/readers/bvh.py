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
    MAX_ABS_TIME_S, MAX_RATE_HZ, ROT_BY_AXIS, body_extent, check_bounded, fail, frame_from_left, guarded, heading_frame,
    infer_length_unit, length_scale_m, parse_rows, read_text, resolve, text_lines, yup_to_world,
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
    """The words of the HIERARCHY section with their line numbers (read up to the MOTION line)."""

    def __init__(self, path, lines) -> None:
        self.path = path
        self.toks: list[tuple[str, int]] = []
        self.lines = lines  # (line number, text) pairs, consumed lazily
        self.i = 0

    def tokenize_until_motion(self) -> int:
        """Collect the words up to the ``MOTION`` line; its line number (-1 where there is none)."""
        for ln, line in self.lines:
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
        if not abs(v) <= MAX_ABS_FILE_VALUE:
            raise fail(self.path, f"line {ln}", f"{what} is {t!r}; expected a finite number within +-{MAX_ABS_FILE_VALUE:g}")
        return v


#: Largest |value| in a BVH file (OFFSET, channel values): lengths in any unit and degrees stay far
#: below it; the Motion's positions are bounded again in metres (MAX_ABS_POSITION_M).
MAX_ABS_FILE_VALUE = 1e8


def _parse_joint_head(tk: _Tokens, joints: list[BvhJoint], names: set[str], kind_line: int, name: str,
                      parent: int, is_end: bool) -> int:
    """``{ OFFSET x y z [CHANNELS n ...]`` of one joint, appended to ``joints``; returns its index."""
    path = tk.path
    tk.expect("{")
    tk.expect("OFFSET")
    off = tuple(tk.number("OFFSET component") for _ in range(3))
    chans: tuple[str, ...] = ()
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
    return len(joints) - 1


def _parse_hierarchy(tk: _Tokens) -> list[BvhJoint]:
    """The joints of ``ROOT ... }`` in file order (parents first), without recursion: a stack of
    open joints, so a hierarchy thousands of joints deep parses like a shallow one."""
    path = tk.path
    t, ln = tk.next("ROOT")
    if t != "ROOT":
        raise fail(path, f"line {ln}", f"expected ROOT, got {t!r}")
    rn, _ = tk.next("the root's name")
    joints: list[BvhJoint] = []
    names: set[str] = set()
    open_joints = [(_parse_joint_head(tk, joints, names, ln, rn, -1, False), False)]  # (index, is End Site)
    while open_joints:
        idx, is_end = open_joints[-1]
        name = joints[idx].name
        t, ln = tk.next("JOINT, End Site or '}'")
        if t == "}":
            open_joints.pop()
        elif is_end:
            raise fail(path, f"line {ln}", f"End Site of {joints[joints[idx].parent].name!r}: expected '}}', got {t!r}")
        elif t == "JOINT":
            jn, _ = tk.next("a joint name")
            open_joints.append((_parse_joint_head(tk, joints, names, ln, jn, idx, False), False))
        elif t == "End":
            tk.expect("Site")
            open_joints.append((_parse_joint_head(tk, joints, names, ln, f"{name}_End", idx, True), True))
        else:
            raise fail(path, f"line {ln}", f"joint {name!r}: expected JOINT, End Site or '}}', got {t!r}")
    return joints


def _motion_header(path, lines, prefix: str, after_line: int) -> tuple[str, int]:
    """The value after ``prefix`` (``Frames:``, ``Frame Time:``) on the next non-blank line, and its line."""
    for ln, line in lines:
        s = line.strip()
        if not s:
            continue
        if not s.startswith(prefix):
            raise fail(path, f"line {ln}", f"expected '{prefix} ...' after MOTION, got {s[:40]!r}")
        return s[len(prefix):].strip(), ln
    raise fail(path, f"line {after_line}", f"expected '{prefix} ...' after MOTION; is the file truncated?")


@guarded
def read_bvh_data(path: str | os.PathLike) -> BvhData:
    """Parse a BVH file; MotionFormatError names the line and what was expected.

    Checks (docs/readers.md): the hierarchy complete (any depth); ``Frames:`` a whole number >= 2
    equal to the rows that follow; ``Frame Time:`` finite, in [1e-6, 1e5] s; every row as many
    values as the channels; values finite within +-MAX_ABS_FILE_VALUE; a last row cut inside its
    last number is a truncated file.
    """
    path = resolve(path)
    text = read_text(path, "a BVH file")
    lines = text_lines(text)
    tk = _Tokens(path, lines)
    motion_line = tk.tokenize_until_motion()
    tk.expect("HIERARCHY")
    joints = _parse_hierarchy(tk)
    t, ln = tk.next("MOTION")
    if t != "MOTION":
        raise fail(path, f"line {ln}", f"expected MOTION after the hierarchy, got {t!r} (a second ROOT is not supported)")
    raw, frames_line = _motion_header(path, lines, "Frames:", motion_line)
    if not raw.isdigit() or int(raw) < 2:
        raise fail(path, f"line {frames_line}", f"Frames must be a whole number >= 2, got {raw!r}")
    n_frames = int(raw)
    raw, dt_line = _motion_header(path, lines, "Frame Time:", frames_line)
    try:
        dt = float(raw)
    except ValueError as exc:
        raise fail(path, f"line {dt_line}", f"Frame Time: must be followed by a number, got {raw!r}", cause=exc) from exc
    if not 1.0 / MAX_RATE_HZ <= dt <= MAX_ABS_TIME_S:
        raise fail(path, f"line {dt_line}", f"Frame Time must be a finite time in [{1.0 / MAX_RATE_HZ:g}, {MAX_ABS_TIME_S:g}] s, got {raw!r}")
    n_ch = sum(len(j.channels) for j in joints)
    if n_ch == 0:
        raise fail(path, f"line {joints[0].line}", "the hierarchy has no CHANNELS; expected at least the root's")
    values, line_nos = parse_rows(path, lines, n_cols=n_ch, split=str.split, column_name=lambda j: f"channel {j + 1}",
                                  n_expected=n_frames, what="channel values (the hierarchy's channels)", row_label="frame")
    del text, lines
    if len(values) != n_frames:
        last = int(line_nos[-1]) if len(line_nos) else dt_line
        raise fail(path, f"line {last}", f"'Frames: {n_frames}' but the file holds {len(values)} frame rows; is it truncated?")
    check_bounded(path, values, MAX_ABS_FILE_VALUE, lambda k: f"line {line_nos[k]}", "a channel value", "(file units, degrees)")
    values.flags.writeable = False
    return BvhData(joints=tuple(joints), frame_time_s=dt, values=values)


POSITION_CHANNELS = ("absolute", "relative")


def _fk_block(data: BvhData, values: NDArray[np.float64], position_channels: str,
              pos_out: NDArray[np.float64]) -> NDArray[np.float64]:
    """FK of one block of frames: joint positions written into ``pos_out`` (t, J, 3), file units;
    returns the rotations (t, J, 3, 3) of the block."""
    t = values.shape[0]
    rot = np.empty((t, len(data.joints), 3, 3))
    c = 0
    for j, jt in enumerate(data.joints):
        trans = np.broadcast_to(np.asarray(jt.offset), (t, 3)).copy()
        R = np.broadcast_to(np.eye(3), (t, 3, 3)).copy()
        for ch in jt.channels:
            v = values[:, c]
            c += 1
            axis = ch[0].lower()
            if ch.endswith("position"):
                k = "xyz".index(axis)
                trans[:, k] = v if position_channels == "absolute" else trans[:, k] + v
            else:
                R = R @ ROT_BY_AXIS[axis](np.deg2rad(v))
        if jt.parent < 0:
            pos_out[:, j] = trans
            rot[:, j] = R
        else:
            Rp = rot[:, jt.parent]
            pos_out[:, j] = pos_out[:, jt.parent] + np.einsum("tij,tj->ti", Rp, trans)
            rot[:, j] = Rp @ R
    return rot


#: frames per FK block: the rotations of one block only are held (a (T, J, 3, 3) array is ~3x the file)
_FK_BLOCK_FRAMES = 1024


def _fk_positions(data: BvhData, position_channels: str, keep_rotation_of: int | None = None
                  ) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
    """Joint positions (T, J, 3), file units, computed block by block; and the rotations (T, 3, 3)
    of joint ``keep_rotation_of`` (None: none kept)."""
    T = data.values.shape[0]
    pos = np.empty((T, len(data.joints), 3))
    kept = None if keep_rotation_of is None else np.empty((T, 3, 3))
    for a in range(0, T, _FK_BLOCK_FRAMES):
        b = min(a + _FK_BLOCK_FRAMES, T)
        rot = _fk_block(data, data.values[a:b], position_channels, pos[a:b])
        if kept is not None:
            kept[a:b] = rot[:, keep_rotation_of]
    return pos, kept


def bvh_forward_kinematics(data: BvhData, *, position_channels: str = "absolute") -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Joint positions (T, J, 3) in file units and rotations (T, J, 3, 3), file axes; vectorised over frames.

    position_channels: "absolute" (a position channel is the joint's translation from its parent,
    the root's is its position in the file's world; the OFFSET is only the rest value of that
    translation and is replaced) or "relative" (added to the OFFSET); see the module docstring.
    (``read_bvh`` computes the same positions block by block, keeping only the root's rotations.)
    """
    if position_channels not in POSITION_CHANNELS:
        raise ConfigError(f"position_channels must be one of {POSITION_CHANNELS}, got {position_channels!r}")
    pos = np.empty((data.values.shape[0], len(data.joints), 3))
    rot = _fk_block(data, data.values, position_channels, pos)
    return pos, rot


@guarded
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
    root = names.index(chosen["pelvis"])
    pos, root_rot = _fk_positions(data, position_channels, keep_rotation_of=root)
    joints, frame_time_s = data.joints, data.frame_time_s
    del data  # the channel values (about the file's size) are no longer needed
    pos *= scale
    if up_axis == "y":  # in place: x_w = x, y_w = -z, z_w = y
        y = pos[..., 1].copy()
        pos[..., 1] = -pos[..., 2]
        pos[..., 2] = y
        del y
        to_world = yup_to_world
    else:
        to_world = lambda v: v  # noqa: E731
    pos.flags.writeable = False  # the Motion keeps views of this one block (record._readonly)
    T = pos.shape[0]
    times = np.arange(T) * frame_time_s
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
        R = heading_frame(to_world(np.einsum("tij,j->ti", root_rot, v)))
        frame_how = f"root {chosen['pelvis']} axis {ax}"
    parents = [j.parent for j in joints]
    bones = [(j, p) for j, p in enumerate(parents) if p >= 0]
    if bones:
        lens = np.array([np.linalg.norm(np.asarray(joints[j].offset)) for j, _ in bones]) + 1e-9
        com = np.zeros((T, 3))
        for (j, p), w in zip(bones, lens):  # sum of bone midpoints weighted by length, one (T, 3) at a time
            com += (0.5 * w) * (pos[:, j] + pos[:, p])
        com /= lens.sum()
    else:
        com = pts["pelvis"].copy()
    skeleton = Skeleton(names=tuple(names), parents=tuple(parents), p_world_m=pos)
    meta = {"source": str(path), "format": "bvh", "frame_rate_hz": 1.0 / frame_time_s, "mapping": chosen,
            "units_in_file": units, "units": units, "units_inferred": inferred, "position_channels": position_channels,
            "up_axis": up_axis, "body_frame": frame_how, "subject_height_m": None,
            "com_method": "bone midpoints weighted by bone length (crude)"}
    return Motion(times_s=times, points_world_m=pts, com_world_m=com, R_world_body=R, surfaces=(floor(floor_height_m),),
                  skeleton=skeleton, meta=meta)


def sniff(head: str) -> bool:
    return head.lstrip().startswith("HIERARCHY")
