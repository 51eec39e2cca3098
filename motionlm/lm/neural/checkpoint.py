"""Neural checkpoints: ``state_dict`` + model config + vocabulary, written atomically.

A checkpoint is a plain dict of tensors, numbers, strings, lists and dicts, so it loads with
``torch.load(path, weights_only=True)`` (never a pickled module):

    {"format": "motionlm.neural", "version": 1, "kind": "final" | "last",
     "config": NeuralConfig.to_dict(), "vocab": [token, ...], "state_dict": {...},
     "fingerprint": str, "metrics": {...}, ... training state for kind == "last"}

``final`` checkpoints (``model.pt``) hold the kept (best-validation) weights; ``last``
checkpoints (``last.pt``) add what resuming needs (optimizer, generator and RNG states, epoch,
early-stopping counters, the best weights so far).
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any, Mapping

import torch

from motionlm._io import atomic_write_bytes
from motionlm.errors import CheckpointError, ConfigError
from motionlm.lm.neural.config import NeuralConfig
from motionlm.lm.scoring import Vocabulary

CHECKPOINT_FORMAT = "motionlm.neural"
CHECKPOINT_VERSION = 1


def save_checkpoint(path: str | Path, payload: Mapping[str, Any]) -> Path:
    """Write ``payload`` (format and version added) atomically: temp file, fsync, rename."""
    buf = io.BytesIO()
    torch.save({"format": CHECKPOINT_FORMAT, "version": CHECKPOINT_VERSION, **payload}, buf)
    return atomic_write_bytes(path, buf.getvalue())


def read_checkpoint(path: str | Path) -> dict[str, Any]:
    """Load and check the envelope of a checkpoint (weights_only=True).

    Raises CheckpointError when the file is missing, truncated/corrupt, holds pickled objects, or
    is not a motionlm neural checkpoint of a supported version.
    """
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"{path}: no such checkpoint file; give the model.pt a training run wrote")
    try:
        obj = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises RuntimeError, UnpicklingError, EOFError, ... for bad files
        raise CheckpointError(
            f"{path}: cannot read the checkpoint ({type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}). "
            "It is truncated, corrupt or not a torch file written by motionlm; retrain or restore it."
        ) from exc
    if not isinstance(obj, dict) or obj.get("format") != CHECKPOINT_FORMAT:
        got = obj.get("format") if isinstance(obj, dict) else type(obj).__name__
        raise CheckpointError(f"{path}: not a motionlm neural checkpoint (format={got!r}, expected {CHECKPOINT_FORMAT!r})")
    if obj.get("version") != CHECKPOINT_VERSION:
        raise CheckpointError(f"{path}: checkpoint version {obj.get('version')!r} is not supported "
                              f"(this motionlm reads version {CHECKPOINT_VERSION})")
    for key in ("config", "vocab", "state_dict"):
        if key not in obj:
            raise CheckpointError(f"{path}: checkpoint lacks its {key!r} entry; it was not written by motionlm")
    return obj


def checkpoint_config(obj: Mapping[str, Any], path: str | Path) -> NeuralConfig:
    try:
        return NeuralConfig.from_mapping(obj["config"])
    except ConfigError as exc:
        raise CheckpointError(f"{path}: the checkpoint's model config is invalid: {exc}") from exc


def checkpoint_vocab(obj: Mapping[str, Any], path: str | Path) -> Vocabulary:
    tokens = obj["vocab"]
    if not isinstance(tokens, (list, tuple)) or not all(isinstance(t, str) for t in tokens):
        raise CheckpointError(f"{path}: the checkpoint's vocabulary is not a list of token strings")
    try:
        return Vocabulary(tokens)
    except ValueError as exc:
        raise CheckpointError(f"{path}: the checkpoint's vocabulary is invalid: {exc}") from exc


def load_weights(model: torch.nn.Module, state_dict: Mapping[str, torch.Tensor], path: str | Path) -> None:
    """Load ``state_dict`` into ``model``; a mismatch (another architecture or size) is a CheckpointError."""
    try:
        model.load_state_dict(state_dict, strict=True)
    except (RuntimeError, KeyError, TypeError) as exc:
        first = str(exc).strip().splitlines()
        raise CheckpointError(
            f"{path}: the weights do not fit a {type(model).__name__} of this config "
            f"({' '.join(first[:2])[:300]}). The checkpoint belongs to another architecture or size."
        ) from exc
