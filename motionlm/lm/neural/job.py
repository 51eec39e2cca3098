"""The train app's library function: k-fold CV of one neural configuration into one metrics.json.

``experiments/train.py`` composes the config, loads the corpus and calls :func:`train_job`;
tests call it directly. The run directory then holds::

    metrics.json        CVResult.to_metrics(kind='lstm'|'transformer'): the n-gram sweep's schema
    provenance.json     motionlm._io.provenance(seed)
    tb/                 TensorBoard hparams: the flattened config with the CV perplexities
    fold<k>/model.pt    the kept weights (load_scorer), fold<k>/last.pt (resume), fold<k>/tb/ (TensorBoard)
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any, Mapping

from motionlm._io import atomic_write_json, provenance
from motionlm.corpus import PoseCorpus
from motionlm.errors import ConfigError
from motionlm.lm.neural.api import cross_validate_neural
from motionlm.lm.neural.config import NeuralConfig


def flatten(cfg: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """{'model': {'lr': 0.01}} -> {'model.lr': 0.01} (the flattened config of metrics.json)."""
    out: dict[str, Any] = {}
    for key, value in cfg.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            out.update(flatten(value, prefix=f"{name}."))
        else:
            out[name] = value
    return out


def train_job(corpus: PoseCorpus, cfg: Mapping[str, Any], out_dir: str | Path) -> dict:
    """Cross-validate ``cfg['model']`` on ``corpus``; write metrics.json and provenance.json in ``out_dir``.

    cfg: the resolved app config as plain values: ``model`` (a NeuralConfig mapping), ``seed``,
    ``n_folds``, ``fold_seed`` (None: the SRILM reference rule, fold k = index % n_folds == k).
    Returns the metrics dict (also written). Resumes per fold from ``out_dir/fold<k>``.
    """
    out_dir = Path(out_dir)
    for key in ("model", "seed", "n_folds"):
        if key not in cfg:
            raise ConfigError(f"train: the config lacks {key!r} (see conf/train.yaml)")
    if cfg["seed"] is None:
        raise ConfigError("train: seed must be an integer (seed: 0 in conf/train.yaml), got null")
    model_cfg = dict(cfg["model"])
    NeuralConfig.from_mapping(model_cfg)  # fail before any fold on a bad key
    seed = int(cfg["seed"])
    t0 = time.perf_counter()
    cv = cross_validate_neural(corpus, model_cfg, seed=seed, run_dir=out_dir, n_folds=int(cfg["n_folds"]),
                               fold_seed=cfg.get("fold_seed"))
    prov = provenance(seed)
    metrics = cv.to_metrics(
        kind=str(model_cfg["kind"]), config=flatten(cfg), provenance=prov,
        extra={"corpus": {"motions": len(corpus), "tokens": corpus.n_tokens, "types": len(corpus.vocabulary()),
                          "source": corpus.meta.get("source")},
               "wall_seconds": time.perf_counter() - t0})
    atomic_write_json(out_dir / "metrics.json", metrics)
    atomic_write_json(out_dir / "provenance.json", prov)
    _log_cv_hparams(out_dir, metrics)
    return metrics


def _log_cv_hparams(out_dir: Path, metrics: Mapping[str, Any]) -> None:
    """out_dir/tb: the flattened config with the CV figures, so a grid compares in TensorBoard's HParams tab."""
    from torch.utils.tensorboard import SummaryWriter

    hparams = {k: (v if isinstance(v, (int, float, str, bool)) else str(v)) for k, v in metrics["config"].items()}
    pooled = metrics["pooled"] or {}
    values = {"hparam/cv_pooled_ppl": pooled.get("ppl", float("nan")), "hparam/cv_mean_ppl": metrics["mean_ppl"],
              "hparam/cv_std_ppl": metrics["std_ppl"], "hparam/cv_folds_ok": float(metrics["folds_ok"])}
    with SummaryWriter(log_dir=str(out_dir / "tb")) as writer:
        writer.add_hparams(hparams, {k: float(v) for k, v in values.items()}, run_name=".")
