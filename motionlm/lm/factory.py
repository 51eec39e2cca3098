"""Build any model from its configuration: one entry point for apps (sweep, train, plan, reproduce).

A model configuration is a mapping with ``kind`` ('ngram' | 'lstm' | 'transformer') and the
kind's own settings (conf/model/<kind>.yaml). ``fit_scorer`` trains on sentences; ``load_scorer``
reads a saved model (an ARPA file or a neural checkpoint). Both return a Scorer, so callers never
branch on the model type.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable, Mapping, Sequence

from motionlm.errors import ConfigError
from motionlm.lm.scoring import Scorer


def _fit_ngram(cfg: Mapping, train: Sequence[Sequence[str]], *, seed: int, run_dir: Path | None,
               val: Sequence[Sequence[str]] | None = None) -> Scorer:
    from motionlm.lm.ngram import estimate

    if cfg.get("arpa"):
        return _load_ngram(cfg)
    return estimate(
        [list(s) for s in train], order=int(cfg.get("order", 3)), smoothing=str(cfg.get("smoothing", "gt")),
        interpolate=bool(cfg.get("interpolate", False)), cutoffs=cfg.get("cutoffs", "default"),
        unk=bool(cfg.get("unk", False)),
    )


def _load_ngram(cfg: Mapping) -> Scorer:
    from motionlm.lm.ngram import NgramLM

    path = cfg.get("arpa") or cfg.get("path")
    if not path:
        raise ConfigError("model.arpa: give the ARPA file to load (model=ngram model.arpa=PATH)")
    return NgramLM.read_arpa(path, order=cfg.get("order"))


def _fit_neural(cfg: Mapping, train, *, seed: int, run_dir: Path | None, val=None) -> Scorer:
    from motionlm.lm.neural import fit_from_config

    return fit_from_config(cfg, train, seed=seed, run_dir=run_dir, val_sentences=val)


def _load_neural(cfg: Mapping) -> Scorer:
    from motionlm.lm.neural import load_scorer

    path = cfg.get("checkpoint") or cfg.get("path")
    if not path:
        raise ConfigError(f"model.checkpoint: give the checkpoint to load (model={cfg.get('kind')} model.checkpoint=PATH)")
    return load_scorer(path)


def _check_neural(cfg: Mapping) -> None:
    from motionlm.lm.neural import NeuralConfig

    NeuralConfig.from_mapping(cfg)


_FIT: dict[str, Callable] = {"ngram": _fit_ngram, "lstm": _fit_neural, "transformer": _fit_neural}
_LOAD: dict[str, Callable] = {"ngram": _load_ngram, "lstm": _load_neural, "transformer": _load_neural}


_CHECK: dict[str, Callable] = {"lstm": _check_neural, "transformer": _check_neural}


def _kind(cfg: Mapping) -> str:
    kind = cfg.get("kind")
    if kind not in _FIT:
        raise ConfigError(f"model.kind must be one of {sorted(_FIT)}, got {kind!r}")
    return str(kind)


def fit_scorer(cfg: Mapping, train: Sequence[Sequence[str]], *, seed: int = 0, run_dir: str | Path | None = None,
               val: Sequence[Sequence[str]] | None = None) -> Scorer:
    """Train the model ``cfg`` describes on ``train`` sentences (token strings)."""
    return _FIT[_kind(cfg)](cfg, train, seed=seed, run_dir=Path(run_dir) if run_dir else None, val=val)


def check_model_config(cfg: Mapping) -> None:
    """Raise ConfigError now for a configuration ``fit_scorer`` would refuse (an unknown kind, a
    misspelt or mistyped neural key), so a job fails before its first fold."""
    check = _CHECK.get(_kind(cfg))
    if check is not None:
        check(cfg)


def load_scorer(cfg: Mapping) -> Scorer:
    """Load a saved model: ``model.arpa`` for n-grams, ``model.checkpoint`` for neural models."""
    return _LOAD[_kind(cfg)](cfg)
