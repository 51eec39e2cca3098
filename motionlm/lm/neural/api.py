"""The neural model's entry points for the model factory: fit and load.

``fit_from_config(model_cfg, train_sentences, seed=..., run_dir=...)`` and
``load_scorer(checkpoint_path)`` are what ``motionlm.lm.factory`` calls for ``kind: lstm`` and
``kind: transformer``; both return a :class:`NeuralScorer`. Cross-validation (the train app) is
``motionlm.study.jobs.run_cv_job`` with ``motionlm.lm.factory.fit_scorer``, as for every model.
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping, Sequence

from motionlm.errors import CheckpointError
from motionlm.lm.neural.checkpoint import checkpoint_config, checkpoint_vocab, load_weights, read_checkpoint
from motionlm.lm.neural.config import NeuralConfig
from motionlm.lm.neural.model import build_model, resolve_device
from motionlm.lm.neural.scorer import NeuralScorer
from motionlm.lm.neural.training import build_vocabulary, check_sentences, make_logit_mask, train


def load_scorer(checkpoint_path: str | Path) -> NeuralScorer:
    """A NeuralScorer from a ``model.pt`` (or ``last.pt``) checkpoint, read with weights_only=True.

    Raises CheckpointError: missing, corrupt or foreign file, or weights that do not fit the
    architecture the checkpoint's config describes.
    """
    path = Path(checkpoint_path)
    obj = read_checkpoint(path)
    config = checkpoint_config(obj, path)
    vocab = checkpoint_vocab(obj, path)
    model = build_model(config, len(vocab), make_logit_mask(vocab, open_vocab=config.open_vocab))
    load_weights(model, obj["state_dict"], path)
    return NeuralScorer(model.to(resolve_device(config.device)).eval(), vocab, config)


def fit_from_config(model_cfg: Mapping, train_sentences: Sequence[Sequence[str]], *, seed: int,
                    run_dir: Path | None, val_sentences: Sequence[Sequence[str]] | None = None) -> NeuralScorer:
    """Train (or, with ``model_cfg['checkpoint']``, load) the model ``model_cfg`` describes.

    model_cfg: a plain mapping with the keys of NeuralConfig (conf/model/lstm.yaml).
    A given checkpoint must match ``kind`` and the vocabulary of ``train_sentences``; otherwise
    CheckpointError (a model of another fold or corpus would silently shift the OOV counts).
    """
    config = NeuralConfig.from_mapping(model_cfg)
    if config.checkpoint:
        scorer = load_scorer(config.checkpoint)
        if scorer.config.kind != config.kind:
            raise CheckpointError(f"{config.checkpoint}: holds a {scorer.config.kind} model, but model.kind is "
                                  f"{config.kind!r}; pass model={scorer.config.kind} or another checkpoint")
        expected = build_vocabulary(check_sentences(train_sentences, what="train_sentences"))
        if scorer.vocab != expected:
            missing = sorted(set(expected.tokens) - set(scorer.vocab.tokens))[:5]
            extra = sorted(set(scorer.vocab.tokens) - set(expected.tokens))[:5]
            raise CheckpointError(
                f"{config.checkpoint}: its vocabulary ({len(scorer.vocab)} tokens) is not the one of these training "
                f"sentences ({len(expected)} tokens; missing from the checkpoint {missing}, not in the data {extra}). "
                "It was trained on another corpus or fold; retrain or pick the matching checkpoint.")
        return scorer
    result = train(train_sentences, config, seed=seed, run_dir=run_dir, val_sentences=val_sentences)
    scorer = NeuralScorer(result.model, result.vocab, config)
    scorer.train_result = result  # how it was trained, for reports
    return scorer
