"""The Fig. 5-style figure of a plan: each shape pose as a side-view skeleton at its CoM distance.

Limbs in contact are red, the others grey; the task's hand-support windows are shaded (blue:
right hand only, green: left hand only, orange: both, as in the paper). Skeletons are drawn from
the catalogue's 12-D representatives (LF, RF, LH, RH relative to the pelvis in the body frame,
x forward, z up); without representatives a schematic pose per support is drawn.
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from motionlm.planning.plan import Plan  # noqa: E402
from motionlm.planning.task import LIMB_ORDER, Task  # noqa: E402
from motionlm.segmentation.taxonomy import support_limbs, token_support  # noqa: E402

_SCHEMATIC = {"LF": (0.10, 0.0, -0.95), "RF": (-0.10, 0.0, -0.95), "LH": (0.35, 0.2, 0.05), "RH": (0.35, -0.2, 0.05)}
_RELAXED = {"LF": (-0.05, 0.0, -0.85), "RF": (0.05, 0.0, -0.85), "LH": (0.0, 0.2, -0.25), "RH": (0.0, -0.2, -0.25)}
_SHOULDER_UP_M = 0.45
_HEAD_UP_M = 0.70


def _effectors(token: str, reps: Mapping[str, np.ndarray] | None) -> dict[str, np.ndarray]:
    limbs = support_limbs(token_support(token))
    if reps is not None and token in reps:
        v = np.asarray(reps[token], dtype=float).reshape(4, 3)
        return {limb: v[i] for i, limb in enumerate(LIMB_ORDER)}
    return {limb: np.array(_SCHEMATIC[limb] if limb in limbs else _RELAXED[limb]) for limb in LIMB_ORDER}


def _window_spans(task: Task) -> list[tuple[float, float, str]]:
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


def plan_figure(plan: Plan, task: Task, *, representatives: Mapping[str, np.ndarray] | None = None,
                path: str | Path | None = None, x_stretch: float = 3.0, title: str | None = None):
    """Draw ``plan``; x positions are stretched by ``x_stretch`` so the poses stay apart.

    Returns the matplotlib Figure (saved to ``path`` when given, then closed).
    """
    pos = np.array(plan.positions_m())
    span_m = max(float(pos[-1]), task.distance_m)
    fig, ax = plt.subplots(figsize=(min(4 + 1.6 * span_m, 40), 3.6))
    for a, b, colour in _window_spans(task):
        ax.axvspan(a * x_stretch, b * x_stretch, color=colour, alpha=0.15, lw=0)
    ax.axhline(0.0, color="k", lw=0.8)
    ax.axvline(task.distance_m * x_stretch, color="k", ls=":", lw=0.8)
    for x_m, tok in zip(pos, plan.tokens):
        eff = _effectors(tok, representatives)
        limbs = support_limbs(token_support(tok))
        feet_z = [eff[f][2] for f in ("LF", "RF") if f in limbs] or [min(eff["LF"][2], eff["RF"][2])]
        pelvis = np.array([x_m * x_stretch, -float(np.mean(feet_z))])
        shoulder = pelvis + np.array([0.0, _SHOULDER_UP_M])
        ax.plot(*zip(pelvis, pelvis + np.array([0.0, _HEAD_UP_M])), color="0.35", lw=1.2)
        ax.plot(*(pelvis + np.array([0.0, _HEAD_UP_M + 0.1])), "o", color="0.35", ms=5)
        for limb in LIMB_ORDER:
            root = pelvis if limb in ("LF", "RF") else shoulder
            end = pelvis + np.array([eff[limb][0], eff[limb][2]])
            colour = "red" if limb in limbs else "0.6"
            ax.plot([root[0], end[0]], [root[1], end[1]], color=colour, lw=1.6 if limb in limbs else 1.0)
        ax.text(pelvis[0], -0.18, token_support(tok), rotation=90, ha="center", va="top", fontsize=6)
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
        plt.close(fig)
    return fig
