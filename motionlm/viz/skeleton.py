"""Draw shape poses as stick figures (the catalogue figure and the planner's Fig. 5 use this).

A pose is the 12-D end-effector vector (LF, RF, LH, RH xyz relative to the pelvis, body frame,
metres) and, where available, a full skeleton in the same frame (``(names, parents, (J, 3))``,
as stored in ``ShapePoseCatalogue.skeletons_``). The figure stands on z = 0 (its lower sole
touches the ground line) at ``forward_offset_m`` along the horizontal axis; limbs in contact are
drawn in red, like the paper's figures.
"""

from __future__ import annotations

from typing import Iterable, Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure  # the object API, no pyplot (the plan app draws without it)
from matplotlib.lines import Line2D
from numpy.typing import NDArray

from motionlm.errors import ConfigError, ShapeError
from motionlm.motion.record import LIMBS
from motionlm.segmentation.taxonomy import support_limbs, token_support

CONTACT_COLOUR = "red"
BODY_COLOUR = "0.25"
_VIEWS = {"side": (0, 2), "front": (1, 2), "top": (0, 1)}
# the simple figure drawn without a skeleton: neck above the pelvis, shoulders beside the neck
_NECK_M = np.array([0.0, 0.0, 0.50])
_HEAD_M = np.array([0.0, 0.0, 0.68])
_SHOULDER_Y_M = 0.18
_HIP_Y_M = 0.09


def _limb_chains(parents: Sequence[int], p: NDArray, vec: NDArray, chain_bones: int) -> dict[str, set[int]]:
    """limb -> joints whose bone (joint -> parent) belongs to the limb: the joint nearest to the
    limb's end-effector and its ancestors, ``chain_bones`` bones up."""
    out = {}
    for i, limb in enumerate(LIMBS):
        j = int(np.argmin(np.linalg.norm(p - vec[i], axis=1)))
        chain = set()
        for _ in range(chain_bones):
            if j < 0 or parents[j] < 0:
                break
            chain.add(j)
            j = parents[j]
        out[limb] = chain
    return out


def draw_pose(ax: Axes, vec12: NDArray[np.float64], *, in_contact: Iterable[str] | str = (),
              skeleton: tuple | None = None, forward_offset_m: float = 0.0, view: str = "side",
              colour: str = BODY_COLOUR, contact_colour: str = CONTACT_COLOUR, linewidth: float = 1.5,
              chain_bones: int = 3, label: str | None = None) -> list:
    """Draw one pose on ``ax``; returns the artists: the bones as one LineCollection (one segment
    per bone, in joint order, each with its colour), then the contact points as one Line2D of
    markers (when a limb is in contact), then the label's Text (when given).

    vec12: (12,) end-effectors relative to the pelvis, body frame, metres.
    in_contact: the limbs in contact (a set like {'LF', 'RH'} or a support/token name 'LFRH_2').
    skeleton: (names, parents, p_body_m (J, 3)) in the same frame, or None for a simple figure.
    forward_offset_m: where the pelvis stands along the horizontal axis (side and top views).
    view: 'side' (forward x, up z), 'front' (left y, up z) or 'top' (forward x, left y).

    One collection per pose rather than a Line2D per bone: a plan figure's 25 poses x 18 bones
    drew, laid out and saved in 0.8 s as 450 lines, most of the plan app's figure time.
    """
    vec = np.asarray(vec12, dtype=np.float64)
    if vec.shape != (12,):
        raise ShapeError(f"draw_pose: vec12 must have shape (12,), got {vec.shape}")
    if view not in _VIEWS:
        raise ConfigError(f"draw_pose: view must be one of {sorted(_VIEWS)}, got {view!r}")
    if isinstance(in_contact, str):
        name = in_contact
        contact = set(support_limbs(token_support(name) if "_" in name else name))
    else:
        contact = set(in_contact)
    ee = vec.reshape(4, 3)
    lift = np.array([0.0, 0.0, -min(ee[0, 2], ee[1, 2])])  # the lower sole on the ground line
    shift = np.array([forward_offset_m, 0.0, 0.0]) + lift
    h, v = _VIEWS[view]
    segments: list[tuple[tuple[float, float], tuple[float, float]]] = []
    colours: list[str] = []

    def seg(a, b, c):
        a, b = a + shift, b + shift
        segments.append(((float(a[h]), float(a[v])), (float(b[h]), float(b[v]))))
        colours.append(c)

    if skeleton is not None:
        _names, parents, p = skeleton
        p = np.asarray(p, dtype=np.float64)
        if p.ndim != 2 or p.shape[1] != 3 or len(parents) != p.shape[0]:
            raise ShapeError(f"draw_pose: skeleton must be (names, parents, (J, 3)) with J parents, got {p.shape}")
        chains = _limb_chains(parents, p, ee, chain_bones)
        red = set().union(*(chains[limb] for limb in contact)) if contact else set()
        for j, parent in enumerate(parents):
            if parent >= 0:
                seg(p[parent], p[j], contact_colour if j in red else colour)
    else:
        pelvis = np.zeros(3)
        seg(pelvis, _NECK_M, colour)
        seg(_NECK_M, _HEAD_M, colour)
        for i, limb in enumerate(LIMBS):
            left = limb[0] == "L"
            root = (np.array([0.0, _HIP_Y_M if left else -_HIP_Y_M, 0.0]) if limb[1] == "F"
                    else _NECK_M + np.array([0.0, _SHOULDER_Y_M if left else -_SHOULDER_Y_M, 0.0]))
            if limb[1] == "F":
                seg(pelvis, root, colour)
            else:
                seg(_NECK_M, root, colour)
            seg(root, ee[i], contact_colour if limb in contact else colour)
    # zorder 2 and round caps: what the Line2D bones had
    artists: list = [ax.add_collection(LineCollection(segments, colors=colours, linewidths=linewidth,
                                                      capstyle="round", zorder=2))]
    points = np.array([ee[i] + shift for i, limb in enumerate(LIMBS) if limb in contact]).reshape(-1, 3)
    if len(points):
        artists.append(ax.add_line(Line2D(points[:, h], points[:, v], color=contact_colour, marker="o",
                                          linestyle="none", ms=3)))
    if label:
        artists.append(ax.text(forward_offset_m if view != "front" else 0.0, -0.12, label, ha="center", va="top",
                               fontsize=6))
    return artists


def plot_catalogue(catalogue, *, view: str = "side", spacing_m: float = 0.9, max_per_row: int = 12) -> Figure:
    """One stick figure per token of a fitted ShapePoseCatalogue, one row per support pose."""
    catalogue._check_fitted()
    rows = []
    for support in catalogue.supports_:
        toks = list(catalogue.support_tokens_[support])
        for start in range(0, len(toks), max_per_row):
            rows.append(toks[start:start + max_per_row])
    n_cols = max((len(r) for r in rows), default=1)
    fig = Figure(figsize=(1.0 + 0.9 * n_cols, 1.9 * len(rows)))
    axes = fig.subplots(len(rows), 1, squeeze=False)
    for ax, toks in zip(axes[:, 0], rows):
        for k, token in enumerate(toks):
            draw_pose(ax, catalogue.representatives_[token], in_contact=token,
                      skeleton=catalogue.skeletons_.get(token), forward_offset_m=k * spacing_m, view=view,
                      label=f"{token} ({catalogue.counts_.get(token, 0)})")
        ax.set_aspect("equal")
        ax.set_xlim(-0.6, (n_cols - 1) * spacing_m + 0.6)
        ax.set_ylim(-0.3, 2.0)
        ax.axhline(0.0, color="0.7", lw=0.5)
        ax.set_axis_off()
    fig.suptitle(f"Shape-pose catalogue ({len(catalogue.tokens_)} tokens, method {catalogue.method})")
    fig.tight_layout()
    return fig
