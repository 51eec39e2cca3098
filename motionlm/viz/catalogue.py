"""The shape-pose catalogue figure: one stick figure per token, one row per support pose.

Drawn with :func:`motionlm.viz.skeleton.plot_catalogue` (the segmentation stage's skeleton
drawing: limbs in contact in red, each token labelled with its training count).
"""

from __future__ import annotations

import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from motionlm.viz.skeleton import plot_catalogue  # noqa: E402


def catalogue_figure(catalogue, *, view: str = "side", max_per_row: int = 12) -> Figure:
    """The figure of a fitted ShapePoseCatalogue (raises NotFittedError before fit)."""
    return plot_catalogue(catalogue, view=view, max_per_row=max_per_row)


def save_catalogue_figure(catalogue, path: str | os.PathLike, *, view: str = "side", dpi: int = 110) -> Path:
    """Draw the catalogue and save it as an image at ``path`` (PNG by extension); returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig = catalogue_figure(catalogue, view=view)
    try:
        fig.savefig(path, dpi=dpi)
    finally:
        plt.close(fig)
    return path


__all__ = ["catalogue_figure", "save_catalogue_figure"]
