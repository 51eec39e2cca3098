"""One sweep job = one model configuration cross-validated on one corpus, written as metrics.json.

A job runs ``motionlm.lm.crossval.cross_validate`` with ``motionlm.lm.factory.fit_scorer`` and
writes ``metrics.json`` (``CVResult.to_metrics``) atomically into its run directory, so a job that
was killed leaves no metrics.json and a finished one always has a whole file. A configuration
that cannot be estimated (SRILM's "one of modified KneserNey discounts is negative", ...) is a
*failed* job: its metrics.json has ``status: failed`` and SRILM's reason in ``error``; the sweep
goes on.

Resuming: when ``metrics.json`` already exists in the run directory for the *same* job
configuration (model settings, folds, seed, corpus fingerprint), the job is not run again and the
stored result is returned (``JobOutcome.reused``). A metrics.json of a *different* configuration
raises :class:`~motionlm.errors.ConfigError`: finished results are never silently overwritten.

Run-directory layout of a job::

    <run_dir>/metrics.json      the result (schema of motionlm.lm.crossval)
    <run_dir>/tb/               TensorBoard: hparams + final metrics, per-fold perplexity
    <run_dir>/fold<k>/          what fit_scorer keeps per fold (neural checkpoints)
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import logging
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterable, Mapping, Sequence

from motionlm._io import atomic_write_json, provenance
from motionlm.corpus import Fold, PoseCorpus
from motionlm.errors import ConfigError
from motionlm.lm.crossval import CVResult, FoldResult, cross_validate
from motionlm.lm.scoring import Scorer

log = logging.getLogger(__name__)

METRICS_FILE = "metrics.json"

#: fit(model_cfg, train_sentences, *, seed, run_dir) -> Scorer; defaults to motionlm.lm.factory.fit_scorer.
ScorerFitFn = Callable[..., Scorer]


@dataclass(frozen=True, kw_only=True)
class CVSettings:
    """How a configuration is cross-validated.

    n_folds: k of k-fold CV (the paper: 5).
    fold_seed: None = SRILM reference rule (motion i is in fold i % k); an int permutes first.
    seed: the model seed; fold k trains with ``seed + k`` (only neural models draw numbers).
    """

    n_folds: int = 5
    fold_seed: int | None = None
    seed: int = 0

    def __post_init__(self) -> None:
        if self.n_folds < 2:
            raise ConfigError(f"cv.n_folds must be >= 2, got {self.n_folds}")


@dataclass(frozen=True, kw_only=True)
class JobOutcome:
    """What a job left in its run directory: the metrics dict, and whether it was reused."""

    run_dir: Path
    metrics: Mapping[str, object]
    reused: bool

    @property
    def status(self) -> str:
        return str(self.metrics.get("status"))

    @property
    def pooled_ppl(self) -> float:
        pooled = self.metrics.get("pooled")
        return float(pooled["ppl"]) if isinstance(pooled, Mapping) else math.nan


def flatten(mapping: Mapping, prefix: str = "") -> dict[str, object]:
    """{'model': {'order': 5}} -> {'model.order': 5}; lists and scalars are kept as values."""
    out: dict[str, object] = {}
    for key, value in mapping.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            out.update(flatten(value, prefix=f"{name}."))
        else:
            out[name] = value
    return out


def _normalise(obj: object) -> object:
    """The value as it reads back from JSON (tuples -> lists, numpy scalars -> Python)."""
    return json.loads(json.dumps(obj, sort_keys=True, default=lambda o: o.item() if hasattr(o, "item") else str(o)))


def corpus_fingerprint(corpus: PoseCorpus) -> str:
    """sha256 of the corpus's SRILM text: two corpora with equal sentences share it."""
    return hashlib.sha256(corpus.to_srilm_text().encode("utf-8")).hexdigest()


def job_config(model_cfg: Mapping, *, cv: CVSettings, corpus: PoseCorpus, corpus_spec: Mapping | None = None) -> dict:
    """The flattened configuration that identifies a job (what resuming compares)."""
    cfg = {
        "model": dict(model_cfg),
        "cv": {"n_folds": cv.n_folds, "fold_seed": cv.fold_seed, "seed": cv.seed},
        "corpus": {**dict(corpus_spec or {}), "n_motions": len(corpus), "sha256": corpus_fingerprint(corpus)},
    }
    return _normalise(flatten(cfg))  # type: ignore[return-value]


def read_finished(run_dir: str | Path) -> dict | None:
    """The metrics.json of a finished job in ``run_dir``, or None when there is none."""
    path = Path(run_dir) / METRICS_FILE
    if not path.exists():
        return None
    try:
        metrics = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ConfigError(f"{path}: unreadable metrics.json ({exc}); it was not written by a motionlm job "
                          "(those are written atomically). Move it away and rerun.") from exc
    if not isinstance(metrics, dict) or "status" not in metrics or "config" not in metrics:
        raise ConfigError(f"{path}: not a motionlm metrics.json (needs 'status' and 'config'); move it away and rerun")
    return metrics


def _check_same_config(path: Path, stored: Mapping, wanted: Mapping) -> None:
    if stored == wanted:
        return
    keys = sorted(set(stored) | set(wanted))
    diff = [k for k in keys if stored.get(k, "<absent>") != wanted.get(k, "<absent>")]
    shown = ", ".join(f"{k}: {stored.get(k, '<absent>')!r} -> {wanted.get(k, '<absent>')!r}" for k in diff[:4])
    raise ConfigError(
        f"{path}: holds the finished result of a different configuration ({shown}"
        f"{', ...' if len(diff) > 4 else ''}); finished results are never overwritten. "
        "Use another run directory (e.g. a new sweep_name) or remove that one."
    )


def run_cv_job(
    corpus: PoseCorpus,
    model_cfg: Mapping,
    *,
    run_dir: str | Path,
    cv: CVSettings = CVSettings(),
    corpus_spec: Mapping | None = None,
    fit: ScorerFitFn | None = None,
    tensorboard: bool = True,
    resume: bool = True,
    progress: Callable[[str], None] | None = None,
) -> JobOutcome:
    """Cross-validate the model ``model_cfg`` describes on ``corpus``; write ``run_dir/metrics.json``.

    model_cfg: the model configuration (conf/model/<kind>.yaml as a dict, ``kind`` included).
    fit: ``fit(model_cfg, train, *, seed, run_dir) -> Scorer``; default ``fit_scorer``. Fold k
        fits with ``seed = cv.seed + k`` and ``run_dir = run_dir/fold<k>``. A scorer with a
        ``fit_summary`` mapping (a trained neural model: best_epoch, epochs_run, best_val_ppl,
        train_seconds) adds it to its fold's entry in metrics.json.
    resume: reuse a finished metrics.json of the same job configuration (else ConfigError).

    Raises:
        ConfigError: run_dir holds a finished result of another configuration.
    """
    run_dir = Path(run_dir)
    path = run_dir / METRICS_FILE
    config = job_config(model_cfg, cv=cv, corpus=corpus, corpus_spec=corpus_spec)
    stored = read_finished(run_dir)
    if stored is not None:
        _check_same_config(path, _normalise(stored["config"]), config)  # type: ignore[arg-type]
        if resume:
            log.info("%s: finished earlier (%s), reused", run_dir, stored["status"])
            if progress:
                progress(f"{run_dir.name}: reused finished result ({stored['status']})")
            return JobOutcome(run_dir=run_dir, metrics=stored, reused=True)
        raise ConfigError(f"{path}: a finished result exists and resume=False; finished results are never overwritten")

    if fit is None:
        from motionlm.lm.factory import fit_scorer as fit

    model_cfg = dict(model_cfg)
    summaries: dict[int, Mapping] = {}

    def fit_fold(train: list[list[str]], fold: Fold) -> Scorer:
        scorer = fit(model_cfg, train, seed=cv.seed + fold.index, run_dir=run_dir / f"fold{fold.index}")
        summary = getattr(scorer, "fit_summary", None)
        if isinstance(summary, Mapping):
            summaries[fold.index] = summary
        return scorer

    def on_fold(index: int, fr: FoldResult) -> None:
        text = f"ppl={fr.result.ppl:.4f}" if fr.ok else f"FAILED: {fr.error}"
        log.debug("%s fold %d/%d: %s", run_dir.name, index + 1, cv.n_folds, text)
        if progress:
            progress(f"{run_dir.name} fold {index + 1}/{cv.n_folds}: {text}")

    start = time.perf_counter()
    folds = corpus.folds(cv.n_folds, seed=cv.fold_seed)
    result = cross_validate(corpus, fit_fold, folds=folds, progress=on_fold)
    result = CVResult(tuple(dataclasses.replace(fr, extra={**dict(fr.extra), **summaries[fr.fold]})
                            if fr.fold in summaries else fr for fr in result.folds))
    elapsed_s = time.perf_counter() - start
    metrics = result.to_metrics(
        kind=str(model_cfg.get("kind", "unknown")), config=config, provenance=provenance(cv.seed),
        extra={"elapsed_s": round(elapsed_s, 3)},
    )
    run_dir.mkdir(parents=True, exist_ok=True)
    if tensorboard:
        log_to_tensorboard(run_dir / "tb", metrics, result)
    atomic_write_json(path, metrics)  # last: a metrics.json means the job finished
    return JobOutcome(run_dir=run_dir, metrics=metrics, reused=False)


def _hparam_value(value: object) -> object:
    if value is None:
        return "none"
    if isinstance(value, (bool, int, float, str)):
        return value
    return str(value)


def log_to_tensorboard(log_dir: str | Path, metrics: Mapping, result: CVResult | None = None) -> Path:
    """Log a job's hyperparameters and final metrics (and per-fold ppl) for ``tensorboard --logdir``.

    The hparams are the job configuration without the corpus fingerprint; the metrics are
    ``cv/pooled_ppl``, ``cv/mean_ppl``, ``cv/std_ppl``, ``cv/folds_ok`` (NaN when failed).
    """
    from torch.utils.tensorboard import SummaryWriter

    log_dir = Path(log_dir)
    config = metrics.get("config", {})
    hparams = {k: _hparam_value(v) for k, v in config.items() if not k.endswith("sha256")}
    hparams["kind"] = str(metrics.get("kind"))
    hparams["status"] = str(metrics.get("status"))
    pooled = metrics.get("pooled") or {}
    final = {
        "cv/pooled_ppl": float(pooled.get("ppl", math.nan)),
        "cv/mean_ppl": float(metrics.get("mean_ppl", math.nan)),
        "cv/std_ppl": float(metrics.get("std_ppl", math.nan)),
        "cv/folds_ok": float(metrics.get("folds_ok", 0)),
    }
    with SummaryWriter(log_dir=str(log_dir)) as writer:
        if result is not None:
            for fr in result.folds:
                if fr.ok:
                    writer.add_scalar("fold/ppl", fr.result.ppl, global_step=fr.fold)
        writer.add_hparams(hparams, final, run_name=".")
    return log_dir


def job_dirname(model_cfg: Mapping, keys: Sequence[str] = ("order", "smoothing", "interpolate", "cutoffs")) -> str:
    """A stable directory name for a model configuration, like Hydra's override_dirname."""
    parts = [f"{k}={_hparam_value(model_cfg[k])}".lower() for k in keys if k in model_cfg]
    return ",".join([str(model_cfg.get("kind", "model"))] + parts)


def grid(base: Mapping, **axes: Iterable) -> list[dict]:
    """The cartesian product of ``axes`` over ``base`` (last axis fastest), e.g.
    ``grid(ngram_cfg, order=[2, 3], smoothing=["gt", "wb"])``."""
    names = list(axes)
    values = [list(axes[n]) for n in names]
    return [{**dict(base), **dict(zip(names, combo))} for combo in itertools.product(*values)]


def run_sweep(
    corpus: PoseCorpus,
    model_cfgs: Sequence[Mapping],
    *,
    root_dir: str | Path,
    cv: CVSettings = CVSettings(),
    corpus_spec: Mapping | None = None,
    fit: ScorerFitFn | None = None,
    tensorboard: bool = True,
    progress: Callable[[str], None] | None = None,
) -> list[JobOutcome]:
    """Run every configuration in-process (the same job as ``experiments/sweep.py``), one
    directory per job under ``root_dir`` (``job_dirname``); finished jobs are reused."""
    root = Path(root_dir)
    outcomes = []
    for i, model_cfg in enumerate(model_cfgs):
        name = job_dirname(model_cfg)
        if progress:
            progress(f"[{i + 1}/{len(model_cfgs)}] {name}")
        outcomes.append(run_cv_job(corpus, model_cfg, run_dir=root / name, cv=cv, corpus_spec=corpus_spec,
                                   fit=fit, tensorboard=tensorboard, progress=None))
        if progress:
            o = outcomes[-1]
            shown = f"pooled ppl {o.pooled_ppl:.4f}" if o.status == "ok" else f"FAILED ({o.metrics.get('error')})"
            progress(f"    {shown}{' (reused)' if o.reused else ''}")
    return outcomes


__all__ = ["CVSettings", "JobOutcome", "run_cv_job", "run_sweep", "grid", "job_dirname", "job_config",
           "read_finished", "log_to_tensorboard", "flatten", "corpus_fingerprint", "METRICS_FILE"]
