"""KIT MMM motion files, the legacy layout and MMM 2.0, with the MMM reference model's kinematics.

Legacy (``<MMM><Motion>``): ``<Model><File>``, ``<ModelProcessorConfig>`` (``<Height>`` m,
``<Mass>`` kg), ``<JointOrder>``, ``<MotionFrames><MotionFrame>`` with ``<Timestep>`` (s),
``<RootPosition>`` (mm), ``<RootRotation>`` (roll pitch yaw, rad), ``<JointPosition>`` (rad).
MMM 2.0 (``<MMM version="2.0">``): ``<Model path=..>`` holding the processor config, and
``<Sensors>``: ``ModelPose`` (root per ``<Measurement timestep=..>``) and ``Kinematic``
(``<Configuration>`` joint list, ``<JointPosition>`` per measurement). Environment objects are
``<Motion type="object">``; with ``MoCapMarker`` data they become Surfaces (kind from the object's
name or model path: rail -> handrail, table, beam, floor; override with ``objects={name: kind}``).

Points: ``LF``/``RF`` the soles (``LeftFootHeight_joint``/``RightFootHeight_joint``),
``LF/toe``/``RF/toe`` (``LFx_joint``/``RFx_joint``), ``LH``/``RH`` the hands (``Hand L TCP``/
``Hand R TCP``), ``LH/wrist``/``RH/wrist`` (``LWx_joint``/``RWx_joint``), ``pelvis``
(``root_joint``); every model node also as ``node/<name>``. Body frame: the heading of the root
(the model faces +y, its left is -x). CoM: the model's segment masses and CoMs.
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Mapping

import numpy as np
from numpy.typing import NDArray

from motionlm.motion.readers._common import MM_PER_M, fail, heading_frame, is_number, read_xml, resolve
from motionlm.motion.readers.mmm_model import BodyModel, read_body_model, rpy_matrix
from motionlm.motion.record import Motion, Skeleton, Surface, floor

POINT_NODES: dict[str, str] = {
    "LF": "LeftFootHeight_joint", "RF": "RightFootHeight_joint",
    "LF/toe": "LFx_joint", "RF/toe": "RFx_joint",
    "LH": "Hand L TCP", "RH": "Hand R TCP",
    "LH/wrist": "LWx_joint", "RH/wrist": "RWx_joint",
    "pelvis": "root_joint",
}
_SKIP_DRAW = re.compile(r"Finger|Eye|Virtual|Palm|Root$|MidHead")
DEFAULT_MODEL_NAMES = ("mmm_model_winter.xml", "mmm.xml")


def _text_floats(path, el, n: int | None, context: str) -> NDArray[np.float64]:
    """The numbers in an element's text; ``context`` names where it sits (e.g. ``<MotionFrame> 5``)."""
    if el is None:
        raise fail(path, context, "element missing")
    where = f"line {el.sourceline}, <{el.tag}> of {context}"
    txt = (el.text or "").split()
    try:
        vals = np.array([float(v) for v in txt], dtype=np.float64)
    except ValueError as exc:
        bad = next(v for v in txt if not is_number(v))
        raise fail(path, where, f"expected numbers, got {bad!r}", cause=exc) from exc
    if n is not None and len(vals) != n:
        raise fail(path, where, f"expected {n} values, got {len(vals)}")
    if not np.all(np.isfinite(vals)):
        raise fail(path, where, "holds NaN or inf; expected finite numbers")
    return vals


def _find_model(path: Path, ref: str | None, model: str | os.PathLike | BodyModel | None) -> BodyModel:
    if isinstance(model, BodyModel):
        return model
    if model is not None:
        return read_body_model(model)
    cands = []
    if ref:
        cands.append((path.parent / ref).resolve())
        cands.append(path.parent / Path(ref).name)
    cands += [path.parent / n for n in DEFAULT_MODEL_NAMES]
    cands = list(dict.fromkeys(Path(os.path.normpath(c)) for c in cands))  # each path once
    for c in cands:
        if c.is_file():
            return read_body_model(c)
    raise fail(path, "<Model>", f"the reference model {ref!r} is not found (looked at {[str(c) for c in cands]}); pass model=<path to mmm.xml>")


def _config(path, motion_el, subject_height_m, subject_mass_kg):
    cfg = next(motion_el.iter("ModelProcessorConfig"), None)
    height = mass = None
    if cfg is not None:
        h = _child_text(cfg, "Height")
        ms = _child_text(cfg, "Mass")
        try:
            height = float(h[0]) if h else None
            mass = float(ms[0]) if ms else None
        except ValueError as exc:
            raise fail(path, f"line {cfg.sourceline}, <ModelProcessorConfig>", "Height/Mass must be numbers (m, kg)", cause=exc) from exc
    if subject_height_m is not None:
        height = float(subject_height_m)
    if subject_mass_kg is not None:
        mass = float(subject_mass_kg)
    if height is None:
        raise fail(path, f"line {motion_el.sourceline}, <Motion>", "no <ModelProcessorConfig><Height>; pass subject_height_m=")
    if not (0.3 < height < 3.0):
        raise fail(path, f"line {(cfg if cfg is not None else motion_el).sourceline}, <Height>", f"subject height {height} m is implausible; expected metres (0.3-3)")
    return height, mass


def _child_text(el, tag):
    c = el.find(tag)
    if c is None or c.text is None:
        return None
    return c.text.split()


def _legacy_frames(path, motion_el, joint_names_count: int):
    frames = motion_el.find("MotionFrames")
    if frames is None:
        raise fail(path, f"line {motion_el.sourceline}, <Motion>", "no <MotionFrames>; expected the legacy MMM layout")
    fr = frames.findall("MotionFrame")
    if len(fr) < 2:
        raise fail(path, f"line {frames.sourceline}, <MotionFrames>", f"holds {len(fr)} <MotionFrame>; expected at least 2")
    T = len(fr)
    times = np.empty(T)
    pos = np.empty((T, 3))
    rpy = np.empty((T, 3))
    q = np.empty((T, joint_names_count))
    for k, f in enumerate(fr):
        ctx = f"<MotionFrame> {k}"
        where = f"line {f.sourceline}, {ctx}"
        ts = f.find("Timestep")
        if ts is None:
            raise fail(path, where, "lacks <Timestep>; is the file truncated?")
        times[k] = _text_floats(path, ts, 1, ctx)[0]
        for tag, arr, n in (("RootPosition", pos, 3), ("RootRotation", rpy, 3), ("JointPosition", q, joint_names_count)):
            el = f.find(tag)
            if el is None:
                raise fail(path, where, f"lacks <{tag}>; expected {n} values")
            arr[k] = _text_floats(path, el, n, ctx)
    return times, pos, rpy, q


def _measurements(path, sensor, tags: tuple[tuple[str, int], ...]):
    data = sensor.find("Data")
    if data is None:
        raise fail(path, f"line {sensor.sourceline}, <Sensor type={sensor.get('type')!r}>", "lacks <Data>")
    ms = data.findall("Measurement")
    if len(ms) < 2:
        raise fail(path, f"line {data.sourceline}, <Data>", f"holds {len(ms)} <Measurement>; expected at least 2")
    times = np.empty(len(ms))
    out = [np.empty((len(ms), n)) for _, n in tags]
    for k, m in enumerate(ms):
        ctx = f"<Measurement> {k} of <Sensor type={sensor.get('type')!r}>"
        where = f"line {m.sourceline}, {ctx}"
        raw = m.get("timestep")
        try:
            times[k] = float(raw)
        except (TypeError, ValueError) as exc:
            raise fail(path, where, f"timestep must be a number (s), got {raw!r}", cause=exc) from exc
        for (tag, n), arr in zip(tags, out):
            el = m.find(tag)
            if el is None:
                raise fail(path, where, f"lacks <{tag}>; expected {n} values; is the file truncated?")
            arr[k] = _text_floats(path, el, n, ctx)
    return times, out


def _mmm2_frames(path, motion_el):
    sensors = motion_el.find("Sensors")
    if sensors is None:
        raise fail(path, f"line {motion_el.sourceline}, <Motion>", "no <Sensors>; expected MMM 2.0 ModelPose and Kinematic sensors")
    pose = [s for s in sensors.findall("Sensor") if s.get("type") == "ModelPose"]
    kin = [s for s in sensors.findall("Sensor") if s.get("type") == "Kinematic"]
    if not pose:
        raise fail(path, f"line {sensors.sourceline}, <Sensors>", "no <Sensor type='ModelPose'>; expected the root trajectory")
    times, (pos, rpy) = _measurements(path, pose[0], (("RootPosition", 3), ("RootRotation", 3)))
    names: list[str] = []
    cols: list[NDArray] = []
    for s in kin:
        conf = s.find("Configuration")
        jn = [j.get("name") for j in conf.findall("Joint")] if conf is not None else []
        if not jn:
            raise fail(path, f"line {s.sourceline}, <Sensor type='Kinematic'>", "<Configuration> lists no <Joint name=..>")
        kt, (q,) = _measurements(path, s, (("JointPosition", len(jn)),))
        if len(kt) != len(times) or np.max(np.abs(kt - times)) > 1e-6:
            raise fail(path, f"line {s.sourceline}, <Sensor type='Kinematic'>",
                       f"its {len(kt)} timesteps differ from the ModelPose sensor's {len(times)}; expected synchronized sensors")
        names += jn
        cols.append(q)
    q = np.concatenate(cols, axis=1) if cols else np.zeros((len(times), 0))
    return times, pos, rpy, names, q


_KIND_WORDS = (("rail", "handrail"), ("table", "table"), ("beam", "beam"), ("floor", "floor"), ("ground", "floor"))


def _object_surface(path, obj_el, objects: Mapping[str, str] | None) -> tuple[Surface | None, str]:
    name = obj_el.get("name") or f"object@{obj_el.sourceline}"
    model = obj_el.find("Model")
    ref = ""
    if model is not None:
        ref = model.get("path") or (model.findtext("File") or "")
    kind = (objects or {}).get(name)
    if kind is None:
        label = f"{name} {Path(ref).stem}".lower()
        kind = next((k for w, k in _KIND_WORDS if w in label), None)
    if kind is None:
        return None, f"{name}: kind unknown (pass objects={{{name!r}: 'table'|'handrail'|'beam'|'floor'}})"
    markers: dict[str, list[NDArray]] = {}
    for s in obj_el.iter("Sensor"):
        if s.get("type") != "MoCapMarker":
            continue
        for mp in s.iter("MarkerPosition"):
            v = _text_floats(path, mp, 3, f"object {name!r}")
            markers.setdefault(mp.get("name") or "?", []).append(v / MM_PER_M)
    if not markers:
        return None, f"{name}: no MoCapMarker positions, so no geometry"
    pts = np.array([np.mean(v, axis=0) for v in markers.values()])  # (M, 3) mean marker positions
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    if kind == "floor":
        return Surface(name=name, kind="floor", shape="plane", height_m=float(hi[2])), ""
    if kind == "handrail":
        d = np.linalg.norm(pts[:, None] - pts[None], axis=-1)
        i, j = np.unravel_index(np.argmax(d), d.shape)
        return Surface(name=name, kind="handrail", shape="segment", p0_m=tuple(pts[i]), p1_m=tuple(pts[j]), radius_m=0.02), ""
    c = 0.5 * (lo + hi)
    return Surface(name=name, kind=kind, shape="box", center_m=(float(c[0]), float(c[1]), float(hi[2])),
                   half_extent_m=(float(0.5 * (hi[0] - lo[0])), float(0.5 * (hi[1] - lo[1])))), ""


def read_mmm(
    path: str | os.PathLike,
    *,
    model: str | os.PathLike | BodyModel | None = None,
    motion_name: str | None = None,
    subject_height_m: float | None = None,
    subject_mass_kg: float | None = None,
    objects: Mapping[str, str] | None = None,
    floor_height_m: float = 0.0,
) -> Motion:
    """An MMM motion (legacy or 2.0) as a Motion, by forward kinematics of the reference model.

    model: the model XML (default: the file the motion names, resolved beside the motion file,
    else ``mmm_model_winter.xml`` / ``mmm.xml`` beside it). motion_name: which subject
    ``<Motion>`` (default: the first that is not ``type="object"``).
    Raises MotionFormatError (file, line, element, expectation) for any malformed input.
    """
    path = resolve(path)
    root = read_xml(path, "MMM", malformed_hint="is the file truncated?")
    version = root.get("version", "1.0")
    motions = root.findall("Motion")
    subjects = [m for m in motions if (m.get("type") or "").lower() != "object"]
    if motion_name is not None:
        subjects = [m for m in subjects if m.get("name") == motion_name]
    if not subjects:
        raise fail(path, f"line {root.sourceline}, <MMM>", f"no subject <Motion>{'' if motion_name is None else f' named {motion_name!r}'}; found {[m.get('name') for m in motions]}")
    # a subject carries a model processor config; objects written without type="object" do not
    mel = next((m for m in subjects if m.find(".//ModelProcessorConfig") is not None), subjects[0])
    model_el = mel.find("Model")
    ref = None
    if model_el is not None:
        ref = model_el.get("path") or model_el.findtext("File")
    body = _find_model(path, ref.strip() if ref else None, model)
    height_m, mass_kg = _config(path, mel, subject_height_m, subject_mass_kg)
    if version.startswith("2"):
        times, pos_mm, rpy, names, q = _mmm2_frames(path, mel)
        layout = "mmm2"
        where_names = f"line {mel.sourceline}, <Sensor type='Kinematic'><Configuration>"
    else:
        jo = mel.find("JointOrder")
        if jo is None:
            raise fail(path, f"line {mel.sourceline}, <Motion>", "no <JointOrder>; expected the legacy MMM layout")
        names = [j.get("name") for j in jo.findall("Joint")]
        times, pos_mm, rpy, q = _legacy_frames(path, mel, len(names))
        layout = "mmm-legacy"
        where_names = f"line {jo.sourceline}, <JointOrder>"
    unknown = [n for n in names if n not in body.index]
    if unknown:
        raise fail(path, where_names, f"unknown model node(s) {unknown}: not in the model {body.source}; expected joint names of the model")
    not_rev = [n for n in names if body.nodes[body.index[n]].joint_type != "revolute"]
    if not_rev:
        raise fail(path, where_names, f"joint(s) {not_rev} are not revolute joints of the model; expected revolute joint names")
    if len(set(names)) != len(names):
        raise fail(path, where_names, "a joint is listed twice")
    if np.any(np.diff(times) <= 0):
        k = int(np.flatnonzero(np.diff(times) <= 0)[0]) + 1
        raise fail(path, f"frame {k}", f"timesteps must increase strictly; got {times[k - 1]} then {times[k]}")
    T = len(times)
    T_world_root = np.tile(np.eye(4), (T, 1, 1))
    T_world_root[:, :3, :3] = rpy_matrix(rpy[:, 0], rpy[:, 1], rpy[:, 2])
    T_world_root[:, :3, 3] = pos_mm / MM_PER_M
    angles = {n: q[:, k] for k, n in enumerate(names)}
    poses = body.forward_kinematics(T_world_root, angles, scale=height_m)  # (T, N, 4, 4)
    missing = [node for node in POINT_NODES.values() if node not in body.index]
    if missing:
        raise fail(body.source, None, f"the model lacks node(s) {missing}, needed for the contact points; expected an MMM reference model")
    pts = {key: poses[:, body.index[node], :3, 3] for key, node in POINT_NODES.items()}
    for i, n in enumerate(body.nodes):
        pts[f"node/{n.name}"] = poses[:, i, :3, 3]
    R_root = poses[:, body.index["root_joint"], :3, :3]
    R = heading_frame(R_root @ np.array([0.0, 1.0, 0.0]), fallback_world=R_root @ np.array([0.0, 0.0, 1.0]))
    com = body.com_world_m(poses, scale=height_m)
    draw = [i for i, n in enumerate(body.nodes) if not _SKIP_DRAW.search(n.name) and (
        n.name.lower().endswith("segment_joint") or n.name in POINT_NODES.values())]
    draw_set = set(draw)
    parents = []
    for i in draw:
        p = body.nodes[i].parent
        while p >= 0 and p not in draw_set:
            p = body.nodes[p].parent
        parents.append(draw.index(p) if p >= 0 else -1)
    skeleton = Skeleton(names=tuple(body.nodes[i].name for i in draw), parents=tuple(parents), p_world_m=poses[:, draw][..., :3, 3])
    surfaces = [floor(floor_height_m)]
    notes = []
    for obj in (m for m in motions if (m.get("type") or "").lower() == "object"):
        s, note = _object_surface(path, obj, objects)
        if s is not None:
            surfaces.append(s)
        else:
            notes.append(note)
    meta = {
        "source": str(path), "format": layout, "model": body.source, "motion_name": mel.get("name"),
        "subject_height_m": height_m, "subject_mass_kg": mass_kg, "joint_names": list(names),
        "frame_rate_hz": float((T - 1) / (times[-1] - times[0])), "objects_ignored": notes,
        "com_method": "MMM model segment masses and CoMs", "units": "mm", "units_inferred": False,
    }
    return Motion(times_s=times, points_world_m=pts, com_world_m=com, R_world_body=R, surfaces=tuple(surfaces),
                  skeleton=skeleton, meta=meta)


def sniff(head: str) -> bool:
    body = re.sub(r"<\?xml[^>]*\?>|<!--.*?-->", "", head, flags=re.S).lstrip()
    return body.startswith("<MMM")
