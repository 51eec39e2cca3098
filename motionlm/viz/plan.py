"""The Fig. 5-style figure of a plan: each shape pose as a side-view stick figure at its CoM distance.

The poses are drawn by :func:`motionlm.viz.skeleton.draw_pose` (limbs in contact red, the others
grey; the catalogue's full skeleton where it has one); the task's hand-support windows are
shaded (blue: right hand only, green: left hand only, orange: both, as in the paper). A pose is
the catalogue's 12-D representative (LF, RF, LH, RH relative to the pelvis in the body frame,
x forward, z up); without representatives a schematic pose per support is drawn.

viz imports no planning module: a plan and its task reach :func:`plan_figure` as
:class:`PlanLike` / :class:`TaskLike` (a ``motionlm.planning.Plan`` and ``Task`` are both).
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping, Protocol, Sequence

import numpy as np
from matplotlib.figure import Figure  # the object API, no pyplot: Agg renders the PNG, nothing is kept open

from motionlm.motion.record import LIMBS
from motionlm.segmentation.taxonomy import support_limbs, token_support
from motionlm.viz.skeleton import draw_pose

class WindowLike(Protocol):
    """A hand or foot support window along the walk (``motionlm.planning.ContactWindow``)."""

    @property
    def limb(self) -> str: ...
    @property
    def start_m(self) -> float: ...
    @property
    def end_m(self) -> float: ...


class TaskLike(Protocol):
    """What the figures read of a task (``motionlm.planning.Task``)."""

    @property
    def name(self) -> str: ...
    @property
    def distance_m(self) -> float: ...
    @property
    def windows(self) -> Sequence[WindowLike]: ...


class PlanLike(Protocol):
    """What the figures read of a plan (``motionlm.planning.Plan``)."""

    @property
    def tokens(self) -> Sequence[str]: ...
    @property
    def distance_m(self) -> float: ...
    @property
    def score(self) -> float: ...
    def positions_m(self) -> Sequence[float]: ...


# the schematic end-effectors (body frame, m) of a limb in contact and of a free one
_SCHEMATIC = {"LF": (0.10, 0.0, -0.95), "RF": (-0.10, 0.0, -0.95), "LH": (0.35, 0.2, 0.05), "RH": (0.35, -0.2, 0.05)}
_RELAXED = {"LF": (-0.05, 0.0, -0.85), "RF": (0.05, 0.0, -0.85), "LH": (0.0, 0.2, -0.25), "RH": (0.0, -0.2, -0.25)}


def _pose(token: str, reps: Mapping[str, np.ndarray] | None, skeletons: Mapping | None) -> tuple[np.ndarray, tuple | None]:
    """(vec12, skeleton or None) of ``token``: the catalogue's, else the schematic pose of its support."""
    if reps is not None and token in reps:
        return np.asarray(reps[token], dtype=float).reshape(12), (skeletons or {}).get(token)
    limbs = support_limbs(token_support(token))
    return np.concatenate([_SCHEMATIC[limb] if limb in limbs else _RELAXED[limb] for limb in LIMBS]), None


def _window_spans(task: TaskLike) -> list[tuple[float, float, str]]:
    """(start, end, colour) pieces: blue RH only, green LH only, orange both."""
    pts = sorted({p for w in task.windows if w.limb in ("LH", "RH") for p in (w.start_m, w.end_m)})
    spans = []
    for a, b in zip(pts, pts[1:]):
        mid = (a + b) / 2
        lh = any(w.limb == "LH" and w.start_m <= mid <= w.end_m for w in task.windows)
        rh = any(w.limb == "RH" and w.start_m <= mid <= w.end_m for w in task.windows)
        if lh or rh:
            spans.append((a, b, "tab:orange" if lh and rh else ("tab:green" if lh else "tab:blue")))
    return spans


def plan_figure(plan: PlanLike, task: TaskLike, *, representatives: Mapping[str, np.ndarray] | None = None,
                skeletons: Mapping[str, tuple | None] | None = None, path: str | Path | None = None,
                x_stretch: float = 3.0, title: str | None = None):
    """Draw ``plan``; x positions are stretched by ``x_stretch`` so the poses stay apart.

    representatives, skeletons: the catalogue's ``representatives_`` and ``skeletons_``.

    Returns the matplotlib Figure (saved to ``path`` when given), made with the object API: not
    registered with pyplot, so nothing needs closing (``plt.close(fig)`` is harmless).
    """
    pos = np.array(plan.positions_m())
    span_m = max(float(pos[-1]), task.distance_m)
    fig = Figure(figsize=(min(4 + 1.6 * span_m, 40), 3.6))
    ax = fig.subplots()
    for a, b, colour in _window_spans(task):
        ax.axvspan(a * x_stretch, b * x_stretch, color=colour, alpha=0.15, lw=0)
    ax.axhline(0.0, color="k", lw=0.8)
    ax.axvline(task.distance_m * x_stretch, color="k", ls=":", lw=0.8)
    for x_m, tok in zip(pos, plan.tokens):
        vec12, skeleton = _pose(tok, representatives, skeletons)
        draw_pose(ax, vec12, in_contact=tok, skeleton=skeleton, forward_offset_m=x_m * x_stretch, view="side")
        ax.text(x_m * x_stretch, -0.18, token_support(tok), rotation=90, ha="center", va="top", fontsize=6)
    ticks = np.arange(0, np.floor(span_m) + 1)
    ax.set_xticks(ticks * x_stretch, [f"{t:g}" for t in ticks])
    ax.set_xlabel("distance along the walk (m)")
    ax.set_yticks([])
    ax.set_ylim(-0.6, 1.9)
    ax.set_xlim(-0.6, span_m * x_stretch + 0.8)
    ax.set_title(title or f"{task.name or 'task'}: {len(plan.tokens)} poses, {plan.distance_m:.2f} m, "
                          f"score {plan.score:.2f}", fontsize=9)
    for side in ("top", "right", "left"):
        ax.spines[side].set_visible(False)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=110)
    return fig
