"""Neural pose language models: a word-level LSTM and a causal Transformer behind the Scorer protocol.

    from motionlm.lm.neural import NeuralConfig, train, NeuralScorer, fit_from_config, load_scorer

- ``NeuralConfig``: architecture + training settings (conf/model/lstm.yaml, transformer.yaml).
- ``train(sentences, config, seed=..., run_dir=...)``: AdamW, clipping, warm-up + cosine LR, early
  stopping on a split of the training sentences, atomic resumable checkpoints, TensorBoard logs.
- ``NeuralScorer``: ``initial_state`` / batched ``logprobs`` / ``advance`` over a prefix cache.
- ``fit_from_config`` / ``load_scorer``: what ``motionlm.lm.factory`` calls.
- k-fold CV (the train app): ``motionlm.study.jobs.run_cv_job`` with ``motionlm.lm.factory.fit_scorer``.
"""

from typing import TYPE_CHECKING

#: name -> the submodule that defines it; imported on first use (PEP 562), so that reading a
#: configuration (motionlm.lm.neural.config, the apps' typed schema) does not load torch
_NAMES = {
    "fit_from_config": "api", "load_scorer": "api", "read_checkpoint": "checkpoint", "save_checkpoint": "checkpoint",
    "NeuralConfig": "config", "LSTMLM": "model", "TransformerLM": "model", "build_model": "model",
    "NeuralScorer": "scorer", "EmptyTrainingSetError": "training", "EpochStats": "training",
    "TrainResult": "training", "build_vocabulary": "training", "train": "training",
}

if TYPE_CHECKING:  # pragma: no cover
    from motionlm.lm.neural.api import fit_from_config, load_scorer
    from motionlm.lm.neural.checkpoint import read_checkpoint, save_checkpoint
    from motionlm.lm.neural.config import NeuralConfig
    from motionlm.lm.neural.model import LSTMLM, TransformerLM, build_model
    from motionlm.lm.neural.scorer import NeuralScorer
    from motionlm.lm.neural.training import EmptyTrainingSetError, EpochStats, TrainResult, build_vocabulary, train

__all__ = [
    "NeuralConfig", "LSTMLM", "TransformerLM", "build_model", "NeuralScorer", "train", "TrainResult",
    "EpochStats", "EmptyTrainingSetError", "build_vocabulary", "fit_from_config", "load_scorer",
    "read_checkpoint", "save_checkpoint",
]


def __getattr__(name: str):
    module = _NAMES.get(name)
    if module is None:
        raise AttributeError(f"module 'motionlm.lm.neural' has no attribute {name!r}")
    import importlib

    return getattr(importlib.import_module(f"motionlm.lm.neural.{module}"), name)
