"""A timeline of one motion: per-limb contacts (coloured by surface) and the support-pose intervals."""

from __future__ import annotations

from typing import Mapping, Sequence

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from motionlm.motion.record import LIMBS  # noqa: E402
from motionlm.segmentation.contacts import ContactTracks, _runs  # noqa: E402
from motionlm.segmentation.support import SupportInterval  # noqa: E402
from motionlm.segmentation.taxonomy import SUPPORT_POSES  # noqa: E402

_SURFACE_COLOURS = {"floor": "tab:gray", "beam": "tab:brown", "handrail": "tab:blue", "table": "tab:green"}


def _frame_edges_s(times_s: np.ndarray) -> np.ndarray:
    step = float(np.median(np.diff(times_s))) if times_s.size > 1 else 0.01
    return np.concatenate([times_s, [times_s[-1] + step]])


def plot_timeline(tracks: ContactTracks, intervals: Sequence[SupportInterval], *,
                  truth: Mapping[str, np.ndarray] | None = None, tokens: Sequence[str] | None = None,
                  surface_kinds: Mapping[str, str] | None = None, title: str | None = None) -> Figure:
    """Timeline figure: one row per limb (contact bars coloured by surface kind, thin black bars
    for the ground truth where given) and a bottom row of support-pose (or token) intervals.

    surface_kinds: surface name -> kind, for the colours (e.g. ``{s.name: s.kind for s in motion.surfaces}``);
        names that are kinds themselves ('floor') need no entry.
    tokens: one label per interval (shape-pose tokens) instead of the support-pose names.
    """
    kinds = dict(surface_kinds or {})
    edges = _frame_edges_s(tracks.times_s)
    fig, ax = plt.subplots(figsize=(max(6.0, 2.2 * float(edges[-1] - edges[0])), 2.8))
    rows = list(LIMBS) + ["support"]
    for r, limb in enumerate(LIMBS):
        y = len(rows) - 1 - r
        for s, e, name in _runs(tracks.surface[limb]):
            if name == "":
                continue
            kind = kinds.get(name, name)
            ax.broken_barh([(edges[s], edges[e] - edges[s])], (y - 0.35, 0.7),
                           color=_SURFACE_COLOURS.get(kind, "tab:red"), label=kind)
        if truth is not None and limb in truth:
            for s, e, v in _runs(np.asarray(truth[limb], bool)):
                if v:
                    ax.broken_barh([(edges[s], edges[e] - edges[s])], (y - 0.45, 0.1), color="black")
    cmap = plt.get_cmap("tab20")
    order = {name: i for i, name in enumerate(SUPPORT_POSES)}
    labels = list(tokens) if tokens is not None else [iv.support for iv in intervals]
    for iv, text in zip(intervals, labels):
        colour = cmap(order.get(iv.support, 19) % 20)
        ax.broken_barh([(iv.start_s, iv.end_s - iv.start_s)], (-0.4, 0.8), color=colour, edgecolor="white")
        ax.text((iv.start_s + iv.end_s) / 2, 0.0, text, ha="center", va="center", fontsize=5, rotation=90)
    ax.set_yticks(range(len(rows)), list(reversed(rows)))
    ax.set_xlim(edges[0], edges[-1])
    ax.set_ylim(-0.6, len(rows) - 0.4)
    ax.set_xlabel("time (s)")
    handles, names = ax.get_legend_handles_labels()
    unique = dict(zip(names, handles))
    if unique:
        ax.legend(unique.values(), unique.keys(), loc="upper right", fontsize=6, ncol=len(unique))
    if title:
        ax.set_title(title, fontsize=9)
    fig.tight_layout()
    return fig
