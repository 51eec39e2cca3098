"""NeuralConfig: every setting of a neural pose LM (architecture and training), as plain values.

One frozen dataclass serves both architectures; :class:`LSTMConfig` and :class:`TransformerConfig`
carry each one's defaults and are the schemas of conf/model/lstm.yaml and transformer.yaml (which
hold no values of their own). Keys that one architecture does not use (``n_heads``, ``d_ff`` for
the LSTM) are ignored by it. ``NeuralConfig.from_mapping`` is the checked entry from a mapping: an
unknown key or a value of the wrong type or range raises :class:`motionlm.errors.ConfigError`
naming the key.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Mapping

from motionlm.errors import ConfigError

KINDS = ("lstm", "transformer")

#: Settings that change neither the trained weights nor the architecture (excluded from the
#: resume fingerprint, so a resumed run may switch its progress bar off or its thread count).
NON_SEMANTIC_KEYS = ("progress", "resume", "checkpoint", "num_threads", "from_run", "device", "cache_dir")
#: where a model trains and scores: auto (CUDA when torch sees a GPU, else the CPU), cpu, cuda, cuda:N
DEVICES = ("auto", "cpu", "cuda")


@dataclass(frozen=True, slots=True, kw_only=True)
class NeuralConfig:
    """Architecture and training settings of a word-level neural LM over pose tokens.

    kind: 'lstm' | 'transformer'.
    d_model: embedding size = hidden size (input and output embeddings are tied).
    n_layers: LSTM layers or Transformer blocks.
    n_heads, d_ff: attention heads and feed-forward width (Transformer only).
    dropout: on embeddings, between layers and before the output layer (and attention weights).
    lr: peak AdamW learning rate; warmup_steps of linear warm-up, then cosine decay to
        lr * min_lr_ratio at the last step of ``epochs``.
    weight_decay: AdamW decoupled weight decay, applied to matrices only (not biases, norms).
    clip_grad_norm: gradients are clipped to this global L2 norm.
    epochs, batch_size (sentences per step), patience (epochs without validation improvement
        before stopping; the weights of the best validation epoch are kept).
    val_fraction: share of the TRAINING sentences held out for early stopping (at least one
        sentence when > 0); 0 disables early stopping.
    open_vocab: if False (default) ``<unk>`` gets probability 0, so test words outside the
        training vocabulary are OOVs, as for SRILM's closed-vocabulary n-grams.
    checkpoint: load this checkpoint instead of training (see ``fit_from_config``).
    resume: continue from ``run_dir/last.pt`` when it exists and belongs to the same run.
    progress: show a tqdm bar.  num_threads: torch threads while training (0: leave as is).
    device: auto (CUDA when available, else CPU) | cpu | cuda | cuda:N: where the model trains and
        scores (the CPU is deterministic: the same seed gives the same weights; CUDA kernels need
        not be). A checkpoint loads onto ``device`` too.
    cache_dir: a folder of trained models by fingerprint (everything that determines the weights:
        the semantic settings, vocabulary, seed, training and validation sentences): a training whose
        fingerprint is there loads that model instead of training again (a mixture's component,
        a fold-0 refit of a model a cross-validation job already trained); each finished training
        is added to it. None: no cache.
    amp: mixed precision while training (torch.autocast: float16 with a gradient scaler on CUDA,
        bfloat16 on the CPU, where the LSTM recurrence itself stays float32: torch's CPU LSTM
        kernel has no bfloat16 path); scoring always runs in float64.
    """

    kind: str
    d_model: int = 64
    n_layers: int = 1
    n_heads: int = 4
    d_ff: int = 128
    dropout: float = 0.5
    lr: float = 0.01
    weight_decay: float = 0.01
    clip_grad_norm: float = 1.0
    warmup_steps: int = 20
    min_lr_ratio: float = 0.1
    epochs: int = 100
    batch_size: int = 16
    patience: int = 8
    val_fraction: float = 0.1
    open_vocab: bool = False
    checkpoint: str | None = None
    resume: bool = True
    progress: bool = True
    num_threads: int = 1
    from_run: str | None = None
    device: str = "auto"
    amp: bool = False
    cache_dir: str | None = None

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ConfigError(f"model.kind: must be one of {list(KINDS)}, got {self.kind!r}")
        positive = ("d_model", "n_layers", "n_heads", "d_ff", "epochs", "batch_size")
        for name in positive:
            if getattr(self, name) < 1:
                raise ConfigError(f"model.{name}: must be >= 1, got {getattr(self, name)}")
        for name in ("patience", "warmup_steps", "num_threads"):
            if getattr(self, name) < 0:
                raise ConfigError(f"model.{name}: must be >= 0, got {getattr(self, name)}")
        if not 0.0 <= self.dropout < 1.0:
            raise ConfigError(f"model.dropout: must be in [0, 1), got {self.dropout}")
        if not 0.0 <= self.val_fraction < 1.0:
            raise ConfigError(f"model.val_fraction: must be in [0, 1), got {self.val_fraction}")
        if not self.lr > 0.0:
            raise ConfigError(f"model.lr: must be > 0, got {self.lr}")
        if self.weight_decay < 0.0 or self.clip_grad_norm <= 0.0:
            raise ConfigError(f"model.weight_decay must be >= 0 and model.clip_grad_norm > 0, got "
                              f"{self.weight_decay} and {self.clip_grad_norm}")
        if not 0.0 <= self.min_lr_ratio <= 1.0:
            raise ConfigError(f"model.min_lr_ratio: must be in [0, 1], got {self.min_lr_ratio}")
        if not (self.device in DEVICES or (self.device.startswith("cuda:") and self.device[5:].isdigit())):
            raise ConfigError(f"model.device: must be auto, cpu, cuda or cuda:N, got {self.device!r}")
        if self.kind == "transformer" and self.d_model % self.n_heads:
            raise ConfigError(f"model.d_model={self.d_model} must be a multiple of model.n_heads={self.n_heads}")

    @classmethod
    def from_mapping(cls, cfg: Mapping[str, Any]) -> "NeuralConfig":
        """Build from a plain mapping (a resolved Hydra ``model`` node): :class:`LSTMConfig` or
        :class:`TransformerConfig` by its ``kind``, keys absent at that kind's defaults; a wrong type
        or an unknown key raises ConfigError naming the key (:func:`motionlm._config.build`)."""
        from motionlm._config import build

        if isinstance(cfg, NeuralConfig):
            return cfg
        kind = cfg.get("kind") if isinstance(cfg, Mapping) else None
        if kind not in KINDS:
            raise ConfigError(f"model.kind: must be one of {list(KINDS)}, got {kind!r}")
        return build(LSTMConfig if kind == "lstm" else TransformerConfig, cfg, where="model")

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    def semantic_dict(self) -> dict[str, Any]:
        """The settings that determine the trained weights (the resume fingerprint)."""
        return {k: v for k, v in self.to_dict().items() if k not in NON_SEMANTIC_KEYS}

    def architecture_dict(self) -> dict[str, Any]:
        """The settings that determine the shapes of the state_dict."""
        return {k: getattr(self, k) for k in ("kind", "d_model", "n_layers", "n_heads", "d_ff")}


@dataclass(frozen=True, slots=True, kw_only=True)
class LSTMConfig(NeuralConfig):
    """The word-level LSTM (conf/model/lstm.yaml holds these defaults; docs/neural.md says how they
    were chosen: folds 0-1 of the SRILM reference corpus). ``n_heads`` and ``d_ff`` are unused."""

    kind: str = "lstm"


@dataclass(frozen=True, slots=True, kw_only=True)
class TransformerConfig(NeuralConfig):
    """The causal Transformer (conf/model/transformer.yaml holds these defaults)."""

    kind: str = "transformer"
    dropout: float = 0.2
    lr: float = 0.003
    epochs: int = 80
