"""Figures into TensorBoard: a saved PNG logged as an image, so `tensorboard --logdir outputs/` shows plans."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def log_png(writer, tag: str, path: str | Path, global_step: int | None = None) -> None:
    """Log the PNG at ``path`` under ``tag`` with a torch SummaryWriter (RGB, alpha dropped)."""
    import matplotlib.image as mpimg

    img = mpimg.imread(str(path))
    if img.dtype != np.uint8:
        img = (np.clip(img, 0, 1) * 255).astype(np.uint8)
    writer.add_image(tag, img[..., :3], global_step=global_step, dataformats="HWC")
