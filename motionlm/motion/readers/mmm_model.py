"""The MMM reference model (a Simox ``<Robot>`` XML), read from its file, with vectorised FK.

Each ``<RobotNode>`` has an optional ``<Transform>`` (a ``<Matrix4x4 units='mm'>`` with
``row1..row4`` attributes ``c1..c4``, or ``<Translation x y z>`` (mm) + ``<rollpitchyaw>``), an
optional ``<Joint>`` (revolute about ``<axis>``; prismatic joints are the model's fixed
``...segment_joint`` offsets and stay at 0), ``<Child name=..>`` links and ``<Physics>`` with the
segment ``<Mass>`` (fraction of body mass: the masses sum to 1) and ``<CoM>`` (mm, node frame).
Lengths are for a 1 m tall subject: ``scale = height_m`` turns them into metres.

A node's world pose is ``T_world_parent @ T_transform @ Rot(axis, q)``; the chain follows the
model's parent-child order (BP x -> z -> y), not the joint list's alphabetical order.
The model faces +y, z up, its left is -x.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Mapping

import numpy as np
from numpy.typing import NDArray

from motionlm.motion.readers._common import (
    fail, guarded, read_xml, readonly, resolve, rot_axis_angle, rot_x, rot_y, rot_z,
)

MODEL_UNITS_M = {"mm": 1e-3, "m": 1.0, "cm": 1e-2}
#: Largest |number| in a model file (mm for a 1 m subject, angles, mass fractions).
MAX_ABS_MODEL_VALUE = 1e6


@dataclass(frozen=True, eq=False, kw_only=True)
class ModelNode:
    """One RobotNode: local transform (4x4, metres for a 1 m subject), joint, physics."""

    name: str
    parent: int  # index into BodyModel.nodes, -1 for the root
    T_parent_node: NDArray[np.float64]  # (4, 4), translation in metres for a 1 m tall subject
    joint_type: str  # "revolute" | "prismatic" | "fixed"
    axis: tuple[float, float, float]
    mass_fraction: float
    com_node_m: tuple[float, float, float]  # metres for a 1 m tall subject, node frame
    line: int


@dataclass(frozen=True, eq=False, kw_only=True)
class BodyModel:
    """An immutable kinematic tree in topological order (parents before children)."""

    source: str
    nodes: tuple[ModelNode, ...]
    index: Mapping[str, int]

    @property
    def revolute_names(self) -> tuple[str, ...]:
        return tuple(n.name for n in self.nodes if n.joint_type == "revolute")

    def forward_kinematics(
        self,
        T_world_root: NDArray[np.float64],
        joint_angles_rad: Mapping[str, NDArray[np.float64]],
        *,
        scale: float,
    ) -> NDArray[np.float64]:
        """World pose of every node, vectorised over frames.

        T_world_root: (T, 4, 4) in metres; joint_angles_rad: revolute node name -> (T,) (absent
        joints stay at 0); scale: the subject height in metres. Returns T_world_node (T, N, 4, 4).
        """
        T = T_world_root.shape[0]
        out = np.empty((T, len(self.nodes), 4, 4))
        for i, node in enumerate(self.nodes):
            local = node.T_parent_node.copy()
            local[:3, 3] *= scale
            parent = T_world_root if node.parent < 0 else out[:, node.parent]
            pose = parent @ local  # (T, 4, 4)
            q = joint_angles_rad.get(node.name) if node.joint_type == "revolute" else None
            if q is not None:
                rot = rot_axis_angle(np.asarray(node.axis), q)  # (T, 3, 3)
                pose = pose.copy()
                pose[:, :3, :3] = pose[:, :3, :3] @ rot
            out[:, i] = pose
        return out

    def com_world_m(self, T_world_node: NDArray[np.float64], *, scale: float) -> NDArray[np.float64]:
        """Whole-body CoM (T, 3) from the segment masses and CoMs."""
        idx = [i for i, n in enumerate(self.nodes) if n.mass_fraction > 0]
        masses = np.array([self.nodes[i].mass_fraction for i in idx])
        coms = np.array([self.nodes[i].com_node_m for i in idx]) * scale  # (M, 3)
        poses = T_world_node[:, idx]  # (T, M, 4, 4)
        p = np.einsum("tmij,mj->tmi", poses[:, :, :3, :3], coms) + poses[:, :, :3, 3]
        return np.einsum("tmi,m->ti", p, masses) / masses.sum()


def _float(path, el, attr: str, default: float | None = None) -> float:
    raw = el.get(attr)
    if raw is None:
        if default is not None:
            return default
        raise fail(path, f"line {el.sourceline}, <{el.tag}>", f"lacks attribute {attr!r}")
    try:
        v = float(raw)
    except ValueError as exc:
        raise fail(path, f"line {el.sourceline}, <{el.tag} {attr}=...>", f"expected a number, got {raw!r}", cause=exc) from exc
    if not abs(v) <= MAX_ABS_MODEL_VALUE:
        raise fail(path, f"line {el.sourceline}, <{el.tag} {attr}=...>",
                   f"expected a finite number within +-{MAX_ABS_MODEL_VALUE:g}, got {raw!r}")
    return v


def _child(el, tag: str):
    """First child element whose tag matches case-insensitively."""
    low = tag.lower()
    for c in el:
        if isinstance(c.tag, str) and c.tag.lower() == low:
            return c
    return None


def _units(path, el, default: str = "mm") -> float:
    u = (el.get("units") or el.get("unit") or default).lower()
    if u not in MODEL_UNITS_M:
        raise fail(path, f"line {el.sourceline}, <{el.tag}>", f"unknown length unit {u!r}; expected mm, cm or m")
    return MODEL_UNITS_M[u]


def _transform(path, node_el) -> NDArray[np.float64]:
    T = np.eye(4)
    tr = _child(node_el, "Transform")
    if tr is None:
        return T
    mat = _child(tr, "Matrix4x4")
    if mat is not None:
        s = _units(path, mat)
        for r in range(4):
            row = _child(mat, f"row{r + 1}")
            if row is None:
                raise fail(path, f"line {mat.sourceline}, <Matrix4x4>", f"lacks <row{r + 1}>; expected row1..row4 with c1..c4")
            for c in range(4):
                T[r, c] = _float(path, row, f"c{c + 1}")
        T[:3, 3] *= s
        return T
    t = _child(tr, "Translation")
    if t is not None:
        s = _units(path, t)
        T[:3, 3] = [_float(path, t, k, 0.0) * s for k in "xyz"]
    rpy = _child(tr, "rollpitchyaw")
    if rpy is not None:
        unit = (rpy.get("unit") or rpy.get("units") or "radian").lower()
        k = math.pi / 180.0 if unit.startswith("deg") else 1.0
        r, p, y = (_float(path, rpy, a, 0.0) * k for a in ("roll", "pitch", "yaw"))
        T[:3, :3] = rpy_matrix(np.array(r), np.array(p), np.array(y))
    for c in tr:
        if isinstance(c.tag, str) and c.tag.lower() not in ("matrix4x4", "translation", "rollpitchyaw"):
            raise fail(path, f"line {c.sourceline}, <{c.tag}>", "unknown transform element; expected Matrix4x4, or Translation and rollpitchyaw")
    return T


def rpy_matrix(roll: NDArray, pitch: NDArray, yaw: NDArray) -> NDArray[np.float64]:
    """R = Rz(yaw) · Ry(pitch) · Rx(roll), broadcast over frames: (...,) -> (..., 3, 3)."""
    return rot_z(yaw) @ rot_y(pitch) @ rot_x(roll)


@guarded
def read_body_model(path: str | os.PathLike) -> BodyModel:
    """Parse an MMM/Simox model XML. Raises MotionFormatError for malformed XML, unknown child
    nodes, cycles, or bad numbers, naming the line and element."""
    path = resolve(path)
    root = read_xml(path, "Robot", malformed_hint="expected a Simox <Robot> model file", root_hint=" (an MMM reference model)")
    elements = {}
    for el in root.iter("RobotNode"):
        name = el.get("name")
        if not name:
            raise fail(path, f"line {el.sourceline}, <RobotNode>", "lacks a name attribute")
        if name in elements:
            raise fail(path, f"line {el.sourceline}, <RobotNode name={name!r}>", "duplicate node name")
        elements[name] = el
    if not elements:
        raise fail(path, f"line {root.sourceline}", "no <RobotNode> elements; expected an MMM model")
    root_name = root.get("RootNode")
    if root_name is None or root_name not in elements:
        raise fail(path, f"line {root.sourceline}, <Robot RootNode=...>", f"root node {root_name!r} is not a RobotNode of this file")
    nodes: list[ModelNode] = []
    index: dict[str, int] = {}
    stack: list[tuple[str, int]] = [(root_name, -1)]
    while stack:
        name, parent = stack.pop(0)  # breadth first: parents before children
        if name in index:
            raise fail(path, f"line {elements[name].sourceline}, <RobotNode name={name!r}>", "node reached twice: the model is not a tree")
        el = elements[name]
        joint = _child(el, "Joint")
        jtype, axis = "fixed", (0.0, 0.0, 1.0)
        if joint is not None:
            jtype = (joint.get("type") or "fixed").lower()
            if jtype not in ("revolute", "prismatic", "fixed"):
                raise fail(path, f"line {joint.sourceline}, <Joint type={jtype!r}> of {name!r}", "expected revolute, prismatic or fixed")
            if jtype == "revolute":
                ax = _child(joint, "axis")
                if ax is None:
                    raise fail(path, f"line {joint.sourceline}, <Joint> of {name!r}", "revolute joint lacks <axis x y z>")
                axis = tuple(_float(path, ax, k, 0.0) for k in "xyz")
                if np.linalg.norm(axis) < 1e-9:
                    raise fail(path, f"line {ax.sourceline}, <axis> of {name!r}", "axis is zero; expected a direction")
        mass, com = 0.0, (0.0, 0.0, 0.0)
        phys = _child(el, "Physics")
        if phys is not None:
            m_el = _child(phys, "Mass")
            if m_el is not None:
                mass = _float(path, m_el, "value")
                if mass < 0:
                    raise fail(path, f"line {m_el.sourceline}, <Mass> of {name!r}", f"negative mass {mass}")
            c_el = _child(phys, "CoM")
            loc = c_el.get("location", "Custom") if c_el is not None else "Joint"
            if loc not in ("Custom", "Joint"):
                raise fail(path, f"line {c_el.sourceline}, <CoM location={loc!r}> of {name!r}",
                           "unsupported CoM location; expected 'Custom' (x y z in mm, node frame) or 'Joint'")
            if c_el is not None and loc == "Custom":
                s = _units(path, c_el)
                com = tuple(_float(path, c_el, k, 0.0) * s for k in "xyz")
        index[name] = len(nodes)
        nodes.append(ModelNode(name=name, parent=parent, T_parent_node=readonly(_transform(path, el)), joint_type=jtype,
                               axis=axis, mass_fraction=mass, com_node_m=com, line=el.sourceline))
        for c in el:
            if isinstance(c.tag, str) and c.tag == "Child":
                cname = c.get("name")
                if cname not in elements:
                    raise fail(path, f"line {c.sourceline}, <Child name={cname!r}> of {name!r}", "unknown model node: no RobotNode of that name")
                stack.append((cname, index[name]))
    if sum(n.mass_fraction for n in nodes) <= 0:
        raise fail(path, f"line {root.sourceline}", "no segment masses (<Physics><Mass>) reachable from the root; cannot compute a CoM")
    return BodyModel(source=str(path), nodes=tuple(nodes), index=index)
