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
(``root_joint``); the skeleton holds the drawn nodes (no ``node/<name>`` points: all 133 nodes
would take 3.5x the file's memory). Body frame: the heading of the root (the model faces +y, its
left is -x). CoM: the model's segment masses and CoMs.

Reading streams the XML (lxml ``iterparse``): each ``<MotionFrame>`` / ``<Measurement>`` is
parsed into float tables when it ends and removed from the tree; the kinematics run in blocks of
``_FK_CHUNK`` frames. Checks: docs/readers.md, "Bad input".
"""

from __future__ import annotations

import os
import re
from array import array
from pathlib import Path
from typing import Mapping

import numpy as np
from numpy.typing import NDArray

from motionlm.errors import MotionFormatError
from motionlm.motion.readers._common import (
    MAX_ABS_ANGLE_RAD, MAX_ABS_POSITION_M, MAX_ABS_TIME_S, MM_PER_M, check_bounded, check_times_s, fail, guarded,
    heading_frame,
    is_number, resolve,
)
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


#: Frame elements (streamed, then freed) -> the container each must sit in directly.
_FRAME_CONTAINER = {"MotionFrame": "MotionFrames", "Measurement": "Data"}
#: The values of a frame the reader keeps, with their bounds (file units); other children
#: (JointVelocity, JointAcceleration, ...) are skipped unread.
_KEPT_BOUNDS: dict[str, tuple[float, str]] = {
    "Timestep": (MAX_ABS_TIME_S, "s"), "@timestep": (MAX_ABS_TIME_S, "s"),
    "RootPosition": (MAX_ABS_POSITION_M * MM_PER_M, "mm"), "RootRotation": (MAX_ABS_ANGLE_RAD, "rad"),
    "JointPosition": (MAX_ABS_ANGLE_RAD, "rad"), "MarkerPosition": (MAX_ABS_POSITION_M * MM_PER_M, "mm"),
}
_FK_CHUNK = 256  # frames per forward-kinematics block: (256, 133, 4, 4) poses, 4.4 MB


class _Rows:
    """A growing (N, width) float64 table filled one row at a time, in blocks (no Python float
    lists), with the source line of each row."""

    def __init__(self, width: int) -> None:
        self.width = width
        self.blocks = [np.empty((256, width))]
        self.lines = array("l")
        self._used = 0

    @property
    def n(self) -> int:
        return len(self.lines)

    def append(self, row: NDArray[np.float64], line: int) -> None:
        if self._used == len(self.blocks[-1]):
            self.blocks.append(np.empty((min(2 * len(self.blocks[-1]), 65536), self.width)))
            self._used = 0
        self.blocks[-1][self._used] = row
        self._used += 1
        self.lines.append(line)

    def array(self) -> NDArray[np.float64]:
        self.blocks[-1] = self.blocks[-1][: self._used]
        out = self.blocks[0] if len(self.blocks) == 1 else np.concatenate(self.blocks)
        self.blocks, self._used = [out], len(out)
        return out


class _FrameTable:
    """The frames of one container element (<MotionFrames>, or a sensor's <Data>), streamed:
    each kept value key ("RootPosition", "MarkerPosition[name]", "@timestep") -> _Rows, and the
    source line of every frame."""

    def __init__(self, context: str) -> None:
        self.context = context  # how messages name a frame: "<MotionFrame> {k}" or "<Measurement> {k} of <Sensor ...>"
        self.rows: dict[str, _Rows] = {}
        self.widths: dict[str, int | None] = {}  # values per frame of each key, as declared or first seen
        self.lines = array("l")

    @property
    def n(self) -> int:
        return len(self.lines)

    def where(self, k: int) -> str:
        return f"line {self.lines[k]}, {self.context.format(k=k)}"

    def values(self, path, key: str, width: int | None) -> NDArray[np.float64]:
        """The (N, width) values of ``key``, checked finite and within their bounds (every frame
        has them: checked while streaming; MarkerPosition rows need not be in every frame)."""
        label = "the timestep attribute" if key == "@timestep" else f"<{key}>"
        if key not in self.rows:
            raise fail(path, self.where(0), f"lacks {label}; expected {width} values; is the file truncated?")
        rows = self.rows[key]
        if width is not None and rows.width != width:
            raise fail(path, self.where(0), f"{label} holds {rows.width} values; expected {width}")
        out = rows.array()
        tag = key.split("[")[0]
        marker = tag == "MarkerPosition"

        def where(k: int) -> str:
            if marker:
                return f"line {rows.lines[k]}, <MarkerPosition name={key[len(tag) + 1:-1]!r}>"
            el = "" if key == "@timestep" else f"<{key}> of "
            return f"line {rows.lines[k]}, {el}{self.context.format(k=k)}"

        bad = ~np.isfinite(out).all(axis=1)
        if np.any(bad):
            raise fail(path, where(int(np.flatnonzero(bad)[0])), "holds NaN or inf; expected finite numbers")
        bound, unit = _KEPT_BOUNDS[tag]
        check_bounded(path, out, bound, where, "", unit)
        return out


def _numbers(path, text: str | None, where: str, width: int | None) -> NDArray[np.float64]:
    """The numbers of an element's text (or attribute), ``width`` of them where given."""
    txt = (text or "").split()
    try:
        vals = np.array(txt, dtype=np.float64)
    except ValueError as exc:
        bad = next(v for v in txt if not is_number(v))
        raise fail(path, where, f"expected numbers, got {bad!r}", cause=exc) from exc
    if width is not None and len(vals) != width:
        raise fail(path, where, f"expected {width} values, got {len(vals)}")
    return vals


def _expected_width(frame_el, key: str) -> int | None:
    """Values per frame of ``key`` as the document declares them (None: not declared before the frames)."""
    if key in ("Timestep", "@timestep"):
        return 1
    if key != "JointPosition":
        return 3
    holder = frame_el.getparent().getparent()  # <Motion> (legacy) or <Sensor> (MMM 2.0)
    decl = holder.find("JointOrder") if frame_el.tag == "MotionFrame" else holder.find("Configuration")
    return None if decl is None else len(decl.findall("Joint"))


def _frame_context(frame_el) -> str:
    if frame_el.tag == "MotionFrame":
        return "<MotionFrame> {k}"
    sensor = frame_el.getparent().getparent()
    return f"<Measurement> {{k}} of <Sensor type={sensor.get('type')!r}>"


def _take_frame(path, frame_el, tables: dict) -> None:
    """One finished <MotionFrame> / <Measurement>: its kept values into the container's table."""
    container = frame_el.getparent()
    want = _FRAME_CONTAINER[frame_el.tag]
    if container is None or container.tag != want:
        inside = "the document root" if container is None else f"<{container.tag}>"
        raise fail(path, f"line {frame_el.sourceline}, <{frame_el.tag}>",
                   f"sits inside {inside}; expected each <{frame_el.tag}> directly in <{want}> (is a </{frame_el.tag}> misplaced?)")
    table = tables.get(container)
    if table is None:
        table = tables[container] = _FrameTable(_frame_context(frame_el))
    k = table.n
    table.lines.append(frame_el.sourceline)
    ctx = table.context.format(k=k)
    seen = set()
    items = [("@timestep", frame_el.get("timestep"), frame_el)] if frame_el.tag == "Measurement" else []
    for child in frame_el:
        tag = child.tag
        if isinstance(tag, str) and tag in _KEPT_BOUNDS:
            if len(child):
                raise fail(path, f"line {child.sourceline}, <{tag}> of {ctx}", "holds elements; expected numbers only")
            items.append((tag if tag != "MarkerPosition" else f"MarkerPosition[{child.get('name') or '?'}]", child.text, child))
    for key, text, el in items:
        if key in seen:
            raise fail(path, f"line {el.sourceline}, {ctx}", f"holds <{key}> twice; expected one")
        seen.add(key)
        if key == "@timestep" and text is None:
            raise fail(path, f"line {el.sourceline}, {ctx}", "lacks the timestep attribute (s)")
        if key not in table.widths:
            table.widths[key] = _expected_width(frame_el, key)
        where = f"line {el.sourceline}, {ctx}" if el is frame_el else f"line {el.sourceline}, <{el.tag}> of {ctx}"
        vals = _numbers(path, text, where, table.widths[key])
        table.widths[key] = len(vals)
        rows = table.rows.get(key)
        if rows is None:
            if k > 0 and not key.startswith("MarkerPosition"):
                raise fail(path, table.where(0), f"lacks <{key}> (frame {k} has it); expected the same values in every frame")
            rows = table.rows[key] = _Rows(len(vals))
        rows.append(vals, el.sourceline)
    for key, rows in table.rows.items():
        if rows.n != k + 1 and not key.startswith("MarkerPosition"):
            label = "the timestep attribute" if key == "@timestep" else f"<{key}>"
            raise fail(path, f"line {frame_el.sourceline}, {ctx}", f"lacks {label}; expected {rows.width} values; is the file truncated?")


def _stream_mmm(path: Path):
    """The MMM document, read with lxml's iterparse: every <MotionFrame> / <Measurement> is parsed
    into float tables as soon as it ends, then removed from the tree, so memory stays a fraction
    of the file. Returns (root element, {container element: _FrameTable})."""
    from lxml import etree

    tables: dict = {}
    try:
        context = etree.iterparse(str(path), events=("end",), tag=tuple(_FRAME_CONTAINER),
                                  resolve_entities=False, no_network=True)
        for _, el in context:
            _take_frame(path, el, tables)
            el.clear()
            parent = el.getparent()
            while el.getprevious() is not None:
                del parent[0]
        root = context.root
    except MotionFormatError:
        raise
    except etree.XMLSyntaxError as exc:
        raise fail(path, f"line {exc.lineno}", f"malformed XML ({exc.msg}); is the file truncated?", cause=exc) from exc
    except (OSError, UnicodeError, ValueError, etree.LxmlError) as exc:  # a bad byte deep in the file surfaces as OSError
        raise fail(path, None, f"unreadable XML ({exc}); expected an MMM motion file", cause=exc) from exc
    if root is None or root.tag != "MMM":
        tag = None if root is None else root.tag
        raise fail(path, f"line {getattr(root, 'sourceline', 1)}", f"root element is <{tag}>; expected <MMM>")
    return root, tables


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


def _legacy_frames(path, motion_el, joint_names_count: int, tables: dict):
    frames = motion_el.find("MotionFrames")
    if frames is None:
        raise fail(path, f"line {motion_el.sourceline}, <Motion>", "no <MotionFrames>; expected the legacy MMM layout")
    table = tables.get(frames)
    n = 0 if table is None else table.n
    if n < 2:
        raise fail(path, f"line {frames.sourceline}, <MotionFrames>", f"holds {n} <MotionFrame>; expected at least 2")
    times = table.values(path, "Timestep", 1)[:, 0]
    pos = table.values(path, "RootPosition", 3)
    rpy = table.values(path, "RootRotation", 3)
    q = table.values(path, "JointPosition", joint_names_count)
    return times, pos, rpy, q, table


def _measurements(path, sensor, tags: tuple[tuple[str, int], ...], tables: dict):
    data = sensor.find("Data")
    if data is None:
        raise fail(path, f"line {sensor.sourceline}, <Sensor type={sensor.get('type')!r}>", "lacks <Data>")
    table = tables.get(data)
    n = 0 if table is None else table.n
    if n < 2:
        raise fail(path, f"line {data.sourceline}, <Data>", f"holds {n} <Measurement>; expected at least 2")
    times = table.values(path, "@timestep", 1)[:, 0]
    return times, [table.values(path, tag, width) for tag, width in tags], table


def _mmm2_frames(path, motion_el, tables: dict):
    sensors = motion_el.find("Sensors")
    if sensors is None:
        raise fail(path, f"line {motion_el.sourceline}, <Motion>", "no <Sensors>; expected MMM 2.0 ModelPose and Kinematic sensors")
    pose = [s for s in sensors.findall("Sensor") if s.get("type") == "ModelPose"]
    kin = [s for s in sensors.findall("Sensor") if s.get("type") == "Kinematic"]
    if not pose:
        raise fail(path, f"line {sensors.sourceline}, <Sensors>", "no <Sensor type='ModelPose'>; expected the root trajectory")
    times, (pos, rpy), table = _measurements(path, pose[0], (("RootPosition", 3), ("RootRotation", 3)), tables)
    names: list[str] = []
    cols: list[NDArray] = []
    for s in kin:
        conf = s.find("Configuration")
        jn = [j.get("name") for j in conf.findall("Joint")] if conf is not None else []
        if not jn:
            raise fail(path, f"line {s.sourceline}, <Sensor type='Kinematic'>", "<Configuration> lists no <Joint name=..>")
        kt, (q,), _ = _measurements(path, s, (("JointPosition", len(jn)),), tables)
        if len(kt) != len(times) or np.max(np.abs(kt - times)) > 1e-6:
            raise fail(path, f"line {s.sourceline}, <Sensor type='Kinematic'>",
                       f"its {len(kt)} timesteps differ from the ModelPose sensor's {len(times)}; expected synchronized sensors")
        names += jn
        cols.append(q)
    q = np.concatenate(cols, axis=1) if len(cols) != 1 else cols[0]
    if not cols:
        q = np.zeros((len(times), 0))
    return times, pos, rpy, names, q, table


_KIND_WORDS = (("rail", "handrail"), ("table", "table"), ("beam", "beam"), ("floor", "floor"), ("ground", "floor"))


def _object_surface(path, obj_el, objects: Mapping[str, str] | None, tables: dict) -> tuple[Surface | None, str]:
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
        table = tables.get(s.find("Data")) if s.get("type") == "MoCapMarker" else None
        for key, rows in (table.rows.items() if table is not None else ()):
            if key.startswith("MarkerPosition["):
                markers.setdefault(key[len("MarkerPosition["):-1], []).append(table.values(path, key, 3) / MM_PER_M)
    if not markers:
        return None, f"{name}: no MoCapMarker positions, so no geometry"
    pts = np.array([np.concatenate(v).mean(axis=0) for v in markers.values()])  # (M, 3) mean marker positions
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


@guarded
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
    root, tables = _stream_mmm(path)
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
        times, pos_mm, rpy, names, q, table = _mmm2_frames(path, mel, tables)
        layout = "mmm2"
        where_names = f"line {mel.sourceline}, <Sensor type='Kinematic'><Configuration>"
    else:
        jo = mel.find("JointOrder")
        if jo is None:
            raise fail(path, f"line {mel.sourceline}, <Motion>", "no <JointOrder>; expected the legacy MMM layout")
        names = [j.get("name") for j in jo.findall("Joint")]
        times, pos_mm, rpy, q, table = _legacy_frames(path, mel, len(names), tables)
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
    check_times_s(path, times, table.where)
    missing = [node for node in POINT_NODES.values() if node not in body.index]
    if missing:
        raise fail(body.source, None, f"the model lacks node(s) {missing}, needed for the contact points; expected an MMM reference model")
    draw = [i for i, n in enumerate(body.nodes) if not _SKIP_DRAW.search(n.name) and (
        n.name.lower().endswith("segment_joint") or n.name in POINT_NODES.values())]
    # nodes whose positions the Motion keeps: the drawn ones first, so the skeleton is a view
    kept = draw + sorted({body.index[node] for node in POINT_NODES.values()} - set(draw))
    col = {i: c for c, i in enumerate(kept)}
    surfaces = [floor(floor_height_m)]
    notes = []
    for obj in (m for m in motions if (m.get("type") or "").lower() == "object"):
        s, note = _object_surface(path, obj, objects, tables)
        if s is not None:
            surfaces.append(s)
        else:
            notes.append(note)
    p_kept, R_root, com = _kinematics(body, times, pos_mm, rpy, names, q, kept, height_m)
    del pos_mm, rpy, q, tables, table
    pts = {key: p_kept[:, col[body.index[node]]] for key, node in POINT_NODES.items()}
    R = heading_frame(R_root @ np.array([0.0, 1.0, 0.0]), fallback_world=R_root @ np.array([0.0, 0.0, 1.0]))
    del R_root
    draw_set = set(draw)
    parents = []
    for i in draw:
        p = body.nodes[i].parent
        while p >= 0 and p not in draw_set:
            p = body.nodes[p].parent
        parents.append(draw.index(p) if p >= 0 else -1)
    skeleton = Skeleton(names=tuple(body.nodes[i].name for i in draw), parents=tuple(parents), p_world_m=p_kept[:, :len(draw)])
    T = len(times)
    meta = {
        "source": str(path), "format": layout, "model": body.source, "motion_name": mel.get("name"),
        "subject_height_m": height_m, "subject_mass_kg": mass_kg, "joint_names": list(names),
        "frame_rate_hz": float((T - 1) / (times[-1] - times[0])), "objects_ignored": notes,
        "com_method": "MMM model segment masses and CoMs", "units": "mm", "units_inferred": False,
    }
    return Motion(times_s=times, points_world_m=pts, com_world_m=com, R_world_body=R, surfaces=tuple(surfaces),
                  skeleton=skeleton, meta=meta)


def _kinematics(body: BodyModel, times, pos_mm, rpy, names, q, kept: list[int], height_m: float):
    """Forward kinematics in blocks of _FK_CHUNK frames (the (T, 133, 4, 4) poses of a long motion
    would take 19x the file): positions (T, K, 3) of the ``kept`` nodes, the root rotation
    (T, 3, 3) and the CoM (T, 3), world metres."""
    T = len(times)
    p_kept = np.empty((T, len(kept), 3))
    R_root = np.empty((T, 3, 3))
    com = np.empty((T, 3))
    root = body.index["root_joint"]
    for a in range(0, T, _FK_CHUNK):
        b = min(T, a + _FK_CHUNK)
        T_world_root = np.tile(np.eye(4), (b - a, 1, 1))
        T_world_root[:, :3, :3] = rpy_matrix(rpy[a:b, 0], rpy[a:b, 1], rpy[a:b, 2])
        T_world_root[:, :3, 3] = pos_mm[a:b] / MM_PER_M
        angles = {n: q[a:b, k] for k, n in enumerate(names)}
        poses = body.forward_kinematics(T_world_root, angles, scale=height_m)  # (b - a, N, 4, 4)
        p_kept[a:b] = poses[:, :, :3, 3][:, kept]
        R_root[a:b] = poses[:, root, :3, :3]
        com[a:b] = body.com_world_m(poses, scale=height_m)
    return p_kept, R_root, com


def sniff(head: str) -> bool:
    body = re.sub(r"<\?xml[^>]*\?>|<!--.*?-->", "", head, flags=re.S).lstrip()
    return body.startswith("<MMM")
