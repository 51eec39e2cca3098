"""Neural pose language models: a word-level LSTM and a causal Transformer behind the Scorer protocol.

    from motionlm.lm.neural import NeuralConfig, train, NeuralScorer, fit_from_config, load_scorer

- ``NeuralConfig``: architecture + training settings (conf/model/lstm.yaml, transformer.yaml).
- ``train(sentences, config, seed=..., run_dir=...)``: AdamW, clipping, warm-up + cosine LR, early
  stopping on a split of the training sentences, atomic resumable checkpoints, TensorBoard logs.
- ``NeuralScorer``: ``initial_state`` / batched ``logprobs`` / ``advance`` over a prefix cache.
- ``fit_from_config`` / ``load_scorer``: what ``motionlm.lm.factory`` calls.
- k-fold CV (the train app): ``motionlm.study.jobs.run_cv_job`` with ``motionlm.lm.factory.fit_scorer``.
"""

from motionlm.lm.neural.api import fit_from_config, load_scorer
from motionlm.lm.neural.checkpoint import read_checkpoint, save_checkpoint
from motionlm.lm.neural.config import NeuralConfig
from motionlm.lm.neural.model import LSTMLM, TransformerLM, build_model
from motionlm.lm.neural.scorer import NeuralScorer
from motionlm.lm.neural.training import (
    EmptyTrainingSetError,
    EpochStats,
    TrainResult,
    build_vocabulary,
    train,
)

__all__ = [
    "NeuralConfig", "LSTMLM", "TransformerLM", "build_model", "NeuralScorer", "train", "TrainResult",
    "EpochStats", "EmptyTrainingSetError", "build_vocabulary", "fit_from_config", "load_scorer",
    "read_checkpoint", "save_checkpoint",
]
