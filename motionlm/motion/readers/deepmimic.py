"""DeepMimic motion clips (JSON ``{"Loop": .., "Frames": [[44 numbers], ...]}``), by forward kinematics.

A frame is [dt, root xyz (m, y up), root q, chest q, neck q, right hip q, right knee angle,
right ankle q, right shoulder q, right elbow angle, left hip q, left knee angle, left ankle q,
left shoulder q, left elbow angle]; quaternions are (w, x, y, z), knees and elbows rotate about
the local z axis. The humanoid faces +x, y is up and its right side is +z (the left mirrors z).
Output is converted to the world frame (x_w = x, y_w = -z, z_w = y), so the body's left is +y_w.

Points: ``LF``/``RF`` the sole centre under the ankle (the foot box's bottom face), with
``LF/heel``, ``LF/toe`` and (``knee_contacts=True``, the default) ``LF/knee`` so a kneeling leg
counts as a leg support; ``LH``/``RH`` the wrist centres (the hand is a sphere of radius
``HAND_RADIUS_M`` around it); ``pelvis`` the root. Body frame: the heading of the hip axis. CoM: Winter's segment masses over the bones.
"""

from __future__ import annotations

import json
import os

import numpy as np
from numpy.typing import NDArray

from motionlm.motion.readers._common import (
    MAX_RATE_HZ, check_bounded, check_times_s, fail, frame_from_left, guarded, quat_wxyz_to_matrix, read_text,
    resolve, rot_z, winter_com, yup_to_world,
)
from motionlm.motion.record import Motion, Skeleton, floor

N_VALUES = 44
#: Largest |value| in a clip (root position m, angles rad, quaternion components, dt s).
MAX_FILE_VALUE = 1e5
# Link offsets in metres (parent joint -> child joint, parent frame), right side (+z).
OFFSET_CHEST = np.array([0.0, 0.236151, 0.0])
OFFSET_NECK = np.array([0.0, 0.223894, 0.0])
OFFSET_HIP = np.array([0.0, 0.0, 0.084887])
OFFSET_KNEE = np.array([0.0, -0.421546, 0.0])
OFFSET_ANKLE = np.array([0.0, -0.40987, 0.0])
OFFSET_SHOULDER = np.array([-0.02405, 0.2435, 0.18311])
OFFSET_ELBOW = np.array([0.0, -0.274788, 0.0])
OFFSET_WRIST = np.array([0.0, -0.258947, 0.0])
# Foot geometry relative to the ankle, ankle frame (the humanoid's foot box, 1/4 of its URDF size).
FOOT_SOLE = np.array([0.045, -0.05, 0.0])
FOOT_HEEL = np.array([-0.0435, -0.05, 0.0])
FOOT_TOE = np.array([0.1335, -0.05, 0.0])
HEAD_CENTRE = np.array([0.0, 0.175, 0.0])
HAND_RADIUS_M = 0.04

# Column layout of a frame (after dt).
_LAYOUT: tuple[tuple[str, int], ...] = (
    ("root_pos", 3), ("root", 4), ("chest", 4), ("neck", 4),
    ("r_hip", 4), ("r_knee", 1), ("r_ankle", 4), ("r_shoulder", 4), ("r_elbow", 1),
    ("l_hip", 4), ("l_knee", 1), ("l_ankle", 4), ("l_shoulder", 4), ("l_elbow", 1),
)


def _mirror(v: NDArray) -> NDArray:
    return v * np.array([1.0, 1.0, -1.0])


def _apply(R: NDArray, v: NDArray) -> NDArray:
    return np.einsum("tij,j->ti", R, v)


@guarded
def read_deepmimic(path: str | os.PathLike, *, knee_contacts: bool = True, floor_height_m: float = 0.0) -> Motion:
    """A DeepMimic clip as a Motion. Raises MotionFormatError naming the frame and what was expected.

    Checks (docs/readers.md): valid JSON of any nesting; "Frames" a list of at least 2 lists of 44
    numbers, all finite and within +-MAX_FILE_VALUE (m, rad, s); every frame duration but the
    last in [1e-6, 1e7] s; quaternions not zero.
    """
    path = resolve(path)
    text = read_text(path, "a DeepMimic JSON clip")
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise fail(path, f"line {exc.lineno}, column {exc.colno}", f"malformed JSON ({exc.msg}); is the file truncated?", cause=exc) from exc
    except RecursionError as exc:
        raise fail(path, None, "JSON nested too deeply; expected a DeepMimic clip {\"Frames\": [[44 numbers], ...]}", cause=exc) from None
    except ValueError as exc:  # e.g. an integer of more digits than Python converts
        raise fail(path, None, f"unreadable JSON ({exc}); expected a DeepMimic clip", cause=exc) from exc
    del text
    if not isinstance(doc, dict) or "Frames" not in doc:
        raise fail(path, "top level", 'expected a JSON object with a "Frames" list (a DeepMimic clip)')
    frames = doc["Frames"]
    loop = doc.get("Loop")
    loop = loop if loop is None or isinstance(loop, (str, bool, int, float)) else repr(loop)[:80]
    del doc
    if not isinstance(frames, list) or len(frames) < 2:
        raise fail(path, '"Frames"', f"expected a list of at least 2 frames, got {type(frames).__name__} of length {len(frames) if isinstance(frames, list) else '-'}")
    data = np.empty((len(frames), N_VALUES))  # (T, 44)
    for k, f in enumerate(frames):
        if not isinstance(f, list) or len(f) != N_VALUES:
            n = len(f) if isinstance(f, list) else type(f).__name__
            raise fail(path, f'"Frames"[{k}]', f"expected {N_VALUES} numbers (dt, root pos, 13 joints), got {n}")
        if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in f):
            j = next(j for j, v in enumerate(f) if not isinstance(v, (int, float)) or isinstance(v, bool))
            raise fail(path, f'"Frames"[{k}][{j}]', f"expected a number, got {f[j]!r}")
        try:
            data[k] = f
        except OverflowError as exc:  # an integer beyond the float range
            raise fail(path, f'"Frames"[{k}]', f"holds a number beyond the float range; expected values within +-{MAX_FILE_VALUE:g}", cause=exc) from exc
        frames[k] = None  # the row is in `data`: free its Python floats as we go
    del frames
    bad = ~np.isfinite(data).all(axis=1)
    if np.any(bad):
        k = int(np.flatnonzero(bad)[0])
        raise fail(path, f'"Frames"[{k}]', "holds NaN or inf; expected finite numbers")
    check_bounded(path, data, MAX_FILE_VALUE, lambda k: f'"Frames"[{k}]', "a value", "(m, rad, s)")
    dt = data[:, 0]
    short = dt[:-1] < 1.0 / MAX_RATE_HZ
    if np.any(short):
        k = int(np.flatnonzero(short)[0])
        raise fail(path, f'"Frames"[{k}][0]', f"frame duration dt must be >= {1.0 / MAX_RATE_HZ:g} s, got {dt[k]}")
    times = np.concatenate([[0.0], np.cumsum(dt[:-1])])
    check_times_s(path, times, lambda k: f'"Frames"[{k}]')
    cols: dict[str, NDArray] = {}
    c = 1
    for name, n in _LAYOUT:
        cols[name] = data[:, c:c + n]
        c += n
    for name, n in _LAYOUT:
        if n == 4:
            norm = np.linalg.norm(cols[name], axis=1)
            if np.any(norm < 1e-6):
                k = int(np.flatnonzero(norm < 1e-6)[0])
                raise fail(path, f'"Frames"[{k}] ({name} quaternion)', "is zero; expected a unit quaternion (w, x, y, z)")
    q = {name: quat_wxyz_to_matrix(v) for name, v in cols.items() if v.shape[1] == 4}
    p_root = cols["root_pos"]
    R_root = q["root"]
    p_chest = p_root + _apply(R_root, OFFSET_CHEST)
    R_chest = R_root @ q["chest"]
    p_neck = p_chest + _apply(R_chest, OFFSET_NECK)
    p_head = p_neck + _apply(R_chest @ q["neck"], HEAD_CENTRE)
    pts_y: dict[str, NDArray] = {"pelvis": p_root, "chest": p_chest, "neck": p_neck, "head": p_head}
    for side, sign in (("R", 1.0), ("L", -1.0)):
        s = side.lower()
        mir = (lambda v: v) if sign > 0 else _mirror
        p_hip = p_root + _apply(R_root, mir(OFFSET_HIP))
        R_hip = R_root @ q[f"{s}_hip"]
        p_knee = p_hip + _apply(R_hip, OFFSET_KNEE)
        R_knee = R_hip @ rot_z(cols[f"{s}_knee"][:, 0])
        p_ankle = p_knee + _apply(R_knee, OFFSET_ANKLE)
        R_ankle = R_knee @ q[f"{s}_ankle"]
        p_sh = p_chest + _apply(R_chest, mir(OFFSET_SHOULDER))
        R_sh = R_chest @ q[f"{s}_shoulder"]
        p_elbow = p_sh + _apply(R_sh, OFFSET_ELBOW)
        R_elbow = R_sh @ rot_z(cols[f"{s}_elbow"][:, 0])
        p_wrist = p_elbow + _apply(R_elbow, OFFSET_WRIST)
        pts_y.update({
            f"{side}_hip": p_hip, f"{side}_knee": p_knee, f"{side}_ankle": p_ankle,
            f"{side}F": p_ankle + _apply(R_ankle, FOOT_SOLE),
            f"{side}F/heel": p_ankle + _apply(R_ankle, FOOT_HEEL),
            f"{side}F/toe": p_ankle + _apply(R_ankle, FOOT_TOE),
            f"{side}_shoulder": p_sh, f"{side}_elbow": p_elbow, f"{side}H": p_wrist,
        })
    pts = {k: yup_to_world(v) for k, v in pts_y.items()}
    if knee_contacts:
        for side in "LR":
            pts[f"{side}F/knee"] = pts[f"{side}_knee"]
    # Heading from the hip axis (left hip - right hip): unlike the pelvis' forward axis it stays
    # horizontal when the body is pitched (crawling, lying prone).
    R = frame_from_left(pts["L_hip"] - pts["R_hip"])
    segs = [("trunk", 0.5 * (pts["L_hip"] + pts["R_hip"]), pts["neck"]), ("head", pts["head"], pts["head"])]
    for s in "LR":
        segs += [
            ("thigh", pts[f"{s}_hip"], pts[f"{s}_knee"]), ("shank", pts[f"{s}_knee"], pts[f"{s}_ankle"]),
            ("foot", pts[f"{s}F/heel"], pts[f"{s}F/toe"]), ("upper_arm", pts[f"{s}_shoulder"], pts[f"{s}_elbow"]),
            ("forearm", pts[f"{s}_elbow"], pts[f"{s}H"]), ("hand", pts[f"{s}H"], pts[f"{s}H"]),
        ]
    com = winter_com(segs)
    names = ("pelvis", "chest", "neck", "head", "R_hip", "R_knee", "R_ankle", "RF/toe", "L_hip", "L_knee", "L_ankle", "LF/toe",
             "R_shoulder", "R_elbow", "RH", "L_shoulder", "L_elbow", "LH")
    parents = (-1, 0, 1, 2, 0, 4, 5, 6, 0, 8, 9, 10, 1, 12, 13, 1, 15, 16)
    skeleton = Skeleton(names=names, parents=parents, p_world_m=np.stack([pts[n] for n in names], axis=1))
    meta = {"source": str(path), "format": "deepmimic", "loop": loop,
            "frame_rate_hz": float((len(times) - 1) / (times[-1] - times[0])), "hand_radius_m": HAND_RADIUS_M,
            "knee_contacts": knee_contacts, "com_method": "winter segments over the FK bones", "subject_height_m": None,
            "units": "m", "units_inferred": False}
    return Motion(times_s=times, points_world_m=pts, com_world_m=com, R_world_body=R,
                  surfaces=(floor(floor_height_m),), skeleton=skeleton, meta=meta)


def sniff(head: str) -> bool:
    s = head.lstrip()
    return s.startswith("{") and '"Frames"' in head
