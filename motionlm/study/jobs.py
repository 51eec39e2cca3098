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
    <run_dir>/tb/               TensorBoard: the job's HParams session (its hparams, fold/ppl per
                                fold, cv/pooled_ppl, cv/mean_ppl, ...), one run = one row
    <run_dir>/fold<k>/          what fit_scorer keeps per fold (neural checkpoints, per-epoch curves)

TensorBoard's HParams dashboard takes its columns from *one* experiment summary per logdir (with
several it picks one arbitrarily), so a job writes none: :func:`write_sweep_hparams` writes the
sweep's, at ``<sweep folder>/tb/hparams_<digest>/``, declaring only the hparams whose values vary
across the folder's jobs and the metrics ``cv/pooled_ppl`` and ``cv/mean_ppl``. It rescans the
folder's metrics.json files, so every job (any process: Hydra's basic launcher, joblib, SLURM) calls
it when it finishes and the last one leaves the whole sweep's summary.
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import itertools
import json
import logging
import math
import os
import shutil
import time
import uuid
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterable, Mapping, Sequence

from motionlm._io import atomic_write_json, json_float, json_safe, provenance
from motionlm.corpus import Fold, PoseCorpus
from motionlm.errors import ConfigError
from motionlm.lm.crossval import CVResult, FoldResult, cross_validate
from motionlm.lm.scoring import Scorer

log = logging.getLogger(__name__)

METRICS_FILE = "metrics.json"
TB_DIR = "tb"
#: the metrics of a sweep's HParams table (tag, display name); the job's run also logs cv/std_ppl, cv/folds_ok
HPARAMS_METRICS = (("cv/pooled_ppl", "pooled CV perplexity"), ("cv/mean_ppl", "mean fold perplexity"))
#: the sweep summary's run directory under <sweep folder>/tb/ is this prefix + a digest of its content
SWEEP_HPARAMS_PREFIX = "hparams_"
#: numeric per-fold entries of metrics.json logged as fold/<name> (step = fold index)
_FOLD_SCALARS = ("ppl", "ppl1", "best_epoch", "epochs_run", "best_val_ppl")
#: TensorBoard's HParams query pane lists a discrete domain as checkboxes below this many values
_MAX_DISCRETE = 10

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
        return json_float(pooled.get("ppl")) if isinstance(pooled, Mapping) else math.nan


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
    return json.loads(json.dumps(json_safe(obj), sort_keys=True, default=lambda o: o.item() if hasattr(o, "item") else str(o)))


def corpus_fingerprint(corpus: PoseCorpus) -> str:
    """sha256 of the corpus's SRILM text: two corpora with equal sentences share it."""
    return hashlib.sha256(corpus.to_srilm_text().encode("utf-8")).hexdigest()


def _identity(model_cfg: Mapping) -> dict:
    out = {}
    for k, v in dict(model_cfg).items():
        if (k == "from_run" and v is None) or k == "cache_dir":
            continue
        out[k] = _identity(v) if isinstance(v, Mapping) else v
    return out


def job_config(model_cfg: Mapping, *, cv: CVSettings, corpus: PoseCorpus, corpus_spec: Mapping | None = None) -> dict:
    """The flattened configuration that identifies a job (what resuming compares)."""
    cfg = {
        # from_run is a planning pointer (null in every CV job), cache_dir where trained models are
        # kept: neither is part of what identifies a job
        "model": _identity(model_cfg),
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
    if stored is not None and stored.get("failure") == "error":
        log.info("%s: the last attempt failed (%s); running it again", run_dir, stored.get("error"))
        stored = None  # a crashed attempt is no result: rerun (and overwrite it)
    if stored is not None:
        _check_same_config(path, _normalise(stored["config"]), config)  # type: ignore[arg-type]
        if resume:
            log.info("%s: finished earlier (%s), reused", run_dir, stored["status"])
            if tensorboard and _needs_session(run_dir / TB_DIR):
                log_to_tensorboard(run_dir / TB_DIR, stored)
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
        log_to_tensorboard(run_dir / TB_DIR, metrics, result)
    atomic_write_json(path, metrics)  # last: a metrics.json means the job finished
    return JobOutcome(run_dir=run_dir, metrics=metrics, reused=False)


@dataclass(frozen=True, kw_only=True)
class JobSpec:
    """One :func:`run_cv_job` call, as :func:`run_jobs` takes it (picklable: no ``fit``)."""

    corpus: PoseCorpus
    model_cfg: Mapping
    run_dir: Path
    cv: CVSettings
    corpus_spec: Mapping | None = None
    tensorboard: bool = True


def _run_spec(spec: JobSpec, fit: ScorerFitFn | None = None) -> JobOutcome:
    return run_cv_job(spec.corpus, spec.model_cfg, run_dir=spec.run_dir, cv=spec.cv, corpus_spec=spec.corpus_spec,
                      fit=fit, tensorboard=spec.tensorboard)


def run_jobs(specs: Sequence[JobSpec], *, workers: int = 1, fit: ScorerFitFn | None = None,
             progress: Callable[[str], None] | None = None) -> list[JobOutcome]:
    """Run independent jobs (the seeds of one model, ...), in ``workers`` processes when > 1.

    Each job writes its own run directory, so jobs never share a file. With a ``fit`` of the
    caller's (tests' fakes: not picklable), or one worker, they run in this process, in order.
    Worker processes start by ``spawn`` (a fresh interpreter: no torch thread pool inherited from
    a fork). Returns the outcomes in the order of ``specs``.
    """
    if not isinstance(workers, int) or workers < 1:
        raise ConfigError(f"workers must be an int >= 1, got {workers!r}")
    workers = min(workers, len(specs), os.cpu_count() or 1)
    if fit is not None or workers <= 1:
        out = []
        for spec in specs:
            out.append(_run_spec(spec, fit))
            if progress:
                progress(f"{spec.run_dir.parent.name}/{spec.run_dir.name}: pooled ppl {out[-1].pooled_ppl:.4f}")
        return out
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    results: dict[int, JobOutcome] = {}
    with ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn")) as pool:
        futures = {pool.submit(_run_spec, spec): i for i, spec in enumerate(specs)}
        for fut in as_completed(futures):
            i = futures[fut]
            results[i] = fut.result()
            if progress:
                spec = specs[i]
                progress(f"{spec.run_dir.parent.name}/{spec.run_dir.name}: pooled ppl {results[i].pooled_ppl:.4f}")
    return [results[i] for i in range(len(specs))]


#: what a failed job's ``failure`` is: SRILM refused the estimation (a result) or anything else (an error)
FAILURE_ESTIMATION, FAILURE_ERROR = "estimation", "error"
#: where a job's error goes when its metrics.json holds another finished result (never overwritten)
ERROR_FILE = "error.json"


def failure_kind(metrics: Mapping) -> str | None:
    """None for an ok job; ``"estimation"`` when every failed fold is SRILM's refusal
    (``EstimationError``, e.g. a zero count-of-count: a result of the sweep); ``"error"`` for any
    other failure (an exception of the job, a bad input file, another error in a fold)."""
    if metrics.get("status") == "ok":
        return None
    if metrics.get("failure") in (FAILURE_ESTIMATION, FAILURE_ERROR):
        return str(metrics["failure"])
    folds = [f for f in metrics.get("folds") or [] if isinstance(f, Mapping) and f.get("status") != "ok"]
    if folds and all(str(f.get("error") or "").startswith("EstimationError") for f in folds):
        return FAILURE_ESTIMATION
    return FAILURE_ERROR


def record_job_error(run_dir: str | Path, exc: BaseException, *, kind: str, config: Mapping) -> Path:
    """Record a job that raised ``exc`` (not SRILM's refusal): ``status: failed``, ``failure:
    error``, ``error: "<type>: <message>"``, no folds, in ``run_dir/metrics.json`` -- or in
    ``run_dir/error.json`` when metrics.json holds a finished result (never overwritten). A later
    run of the same job reruns it. Returns the file written."""
    run_dir = Path(run_dir)
    path = run_dir / METRICS_FILE
    try:
        stored = read_finished(run_dir)
    except ConfigError:
        stored = {"failure": "unreadable"}
    if stored is not None and stored.get("failure") != FAILURE_ERROR:
        path = run_dir / ERROR_FILE
    message = " ".join(str(exc).split())
    metrics = {
        "schema": 1, "kind": kind, "status": "failed", "failure": FAILURE_ERROR,
        "error": f"{type(exc).__name__}: {message}" if message else type(exc).__name__,
        "config": _normalise(flatten(config)), "n_folds": 0, "folds_ok": 0, "folds": [],
        "mean_ppl": None, "std_ppl": None, "mean_ppl1": None, "pooled": None, "provenance": provenance(None),
    }
    atomic_write_json(path, metrics)
    return path


def _hparam_value(value: object) -> object:
    if value is None:
        return "none"
    if isinstance(value, (bool, int, float, str)):
        return value
    return str(value)


def _tb_value(value: object) -> str | float | bool:
    """A configuration value as an HParams value: bool, float (ints too), or str (None -> 'none')."""
    if value is None:
        return "none"
    if isinstance(value, bool):
        return value
    if isinstance(value, (int, float)):
        return float(value)
    if isinstance(value, str):
        return value
    return json.dumps(value, sort_keys=True, default=str)


def job_hparams(metrics: Mapping) -> dict[str, str | float | bool]:
    """A job's HParams: its flattened configuration (``model.*`` -- every model setting, neural
    ones included --, ``cv.*``, ``corpus.*``) without fingerprints, values as str / float / bool."""
    config = metrics.get("config") or {}
    return {str(k): _tb_value(v) for k, v in sorted(config.items()) if not str(k).endswith("sha256")}


def _hparams_summary(tag: str, data):
    """A Summary holding one HParams plugin message (what tensorboard.plugins.hparams.summary writes)."""
    from tensorboard.compat.proto import summary_pb2
    from tensorboard.plugins.hparams import metadata

    return summary_pb2.Summary(value=[summary_pb2.Summary.Value(
        tag=tag, metadata=metadata.create_summary_metadata(data), tensor=metadata.NULL_TENSOR)])


def _event_files(log_dir: Path) -> list[Path]:
    return sorted(p for p in log_dir.glob("*tfevents*") if p.is_file()) if log_dir.is_dir() else []


def _needs_session(log_dir: Path) -> bool:
    """True when ``log_dir`` holds no HParams session, or one written by the former add_hparams
    (which also wrote a per-job experiment summary, hiding the sweep's)."""
    from tensorboard.plugins.hparams import metadata

    files = _event_files(log_dir)
    if not files:
        return True
    raw = b"".join(p.read_bytes() for p in files)
    return metadata.SESSION_START_INFO_TAG.encode() not in raw or metadata.EXPERIMENT_TAG.encode() in raw


def log_to_tensorboard(log_dir: str | Path, metrics: Mapping, result: CVResult | None = None) -> Path:
    """Write a job's TensorBoard run: one HParams session (a row of the HParams table) in ``log_dir``.

    The run holds the session's hparams (:func:`job_hparams`), the per-fold scalars ``fold/ppl``,
    ``fold/ppl1`` (and ``fold/best_epoch``, ``fold/epochs_run``, ``fold/best_val_ppl`` for neural
    models; step = fold index), the final ``cv/pooled_ppl``, ``cv/mean_ppl``, ``cv/std_ppl``,
    ``cv/folds_ok`` (NaN when failed) and the session's status (success / failure), all from the
    metrics.json dict ``metrics``; ``result`` is accepted for compatibility and not needed. No
    experiment summary: the sweep's (:func:`write_sweep_hparams`) names the columns. Event files
    already in ``log_dir`` are replaced, so logging a job again leaves one session.
    """
    from tensorboard.plugins.hparams import api_pb2, metadata, plugin_data_pb2
    from torch.utils.tensorboard import SummaryWriter

    log_dir = Path(log_dir)
    for old in _event_files(log_dir):
        old.unlink()
    pooled = metrics.get("pooled") or {}
    final = {
        "cv/pooled_ppl": json_float(pooled.get("ppl")),
        "cv/mean_ppl": json_float(metrics.get("mean_ppl")),
        "cv/std_ppl": json_float(metrics.get("std_ppl")),
        "cv/folds_ok": json_float(metrics.get("folds_ok"), 0.0),
    }
    start = plugin_data_pb2.SessionStartInfo(start_time_secs=time.time())
    for name, value in job_hparams(metrics).items():
        if isinstance(value, bool):
            start.hparams[name].bool_value = value
        elif isinstance(value, float):
            start.hparams[name].number_value = value
        else:
            start.hparams[name].string_value = value
    status = api_pb2.STATUS_SUCCESS if metrics.get("status") == "ok" else api_pb2.STATUS_FAILURE
    with SummaryWriter(log_dir=str(log_dir)) as writer:
        writer.file_writer.add_summary(_hparams_summary(
            metadata.SESSION_START_INFO_TAG, plugin_data_pb2.HParamsPluginData(session_start_info=start)))
        for fold in metrics.get("folds") or []:
            if not isinstance(fold, Mapping) or fold.get("status", "ok") != "ok":
                continue
            for name in _FOLD_SCALARS:
                value = fold.get(name)
                if isinstance(value, (int, float)) and not isinstance(value, bool):
                    writer.add_scalar(f"fold/{name}", float(value), global_step=int(fold.get("fold", 0)))
        for tag, value in final.items():
            writer.add_scalar(tag, value, global_step=0)
        writer.file_writer.add_summary(_hparams_summary(
            metadata.SESSION_END_INFO_TAG, plugin_data_pb2.HParamsPluginData(
                session_end_info=plugin_data_pb2.SessionEndInfo(status=status, end_time_secs=time.time()))))
    return log_dir


def _value_key(value: object) -> tuple[str, object]:
    return (type(value).__name__, value)


def _hparam_info(name: str, values: Sequence[object], *, differs: bool):
    """The HParamInfo of ``name`` given its values (bool, float or str; mixed -> string): a discrete
    domain of the distinct values, or a [min, max] interval for many numbers."""
    from google.protobuf import struct_pb2
    from tensorboard.plugins.hparams import api_pb2

    distinct = sorted({_value_key(v) for v in values})
    kinds = {k for k, _ in distinct}
    plain = [v for _, v in distinct]
    info = api_pb2.HParamInfo(name=name, differs=differs)  # TensorBoard lists differing hparams first
    if kinds == {"bool"}:
        info.type = api_pb2.DATA_TYPE_BOOL
    elif kinds == {"float"}:
        info.type = api_pb2.DATA_TYPE_FLOAT64
        if len(plain) >= _MAX_DISCRETE:  # too many for checkboxes: a min/max filter
            info.domain_interval.min_value, info.domain_interval.max_value = min(plain), max(plain)
            return info
    else:
        info.type = api_pb2.DATA_TYPE_STRING
    domain = struct_pb2.ListValue()
    for v in plain:
        if isinstance(v, bool):
            domain.values.add().bool_value = v
        elif isinstance(v, float):
            domain.values.add().number_value = v
        else:
            domain.values.add().string_value = str(v)
    info.domain_discrete.CopyFrom(domain)
    return info


def sweep_experiment(jobs_hparams: Sequence[Mapping[str, object]], metrics: Sequence[tuple[str, str]] = HPARAMS_METRICS):
    """The HParams Experiment of a sweep: one HParamInfo (with its domain) per hparam whose value
    differs between the jobs -- a key some jobs lack differs too --, and ``metrics``. When no key
    differs (one job, or one configuration), every hparam is declared."""
    from tensorboard.plugins.hparams import api_pb2

    keys = sorted(set().union(*(set(h) for h in jobs_hparams))) if jobs_hparams else []
    values = {k: [h[k] for h in jobs_hparams if k in h] for k in keys}
    varying = [k for k in keys if len(values[k]) < len(jobs_hparams) or len({_value_key(v) for v in values[k]}) > 1]
    experiment = api_pb2.Experiment(name="motionlm sweep", time_created_secs=0.0)
    for key in varying or keys:
        experiment.hparam_infos.append(_hparam_info(key, values[key], differs=bool(varying)))
    for tag, display in metrics:
        experiment.metric_infos.append(api_pb2.MetricInfo(
            name=api_pb2.MetricName(group="", tag=tag), display_name=display,
            dataset_type=api_pb2.DATASET_VALIDATION))
    return experiment


def sweep_jobs(sweep_dir: str | Path) -> list[dict]:
    """The finished jobs' metrics.json dicts below ``sweep_dir`` (any depth, ``tb/`` folders
    skipped; files that are not a job's result, or unreadable, are left out)."""
    root = Path(sweep_dir)
    jobs = []
    for path in sorted(root.rglob(METRICS_FILE)):
        if TB_DIR in path.relative_to(root).parts[:-1]:
            continue
        try:
            metrics = read_finished(path.parent)
        except ConfigError as exc:
            log.warning("%s", exc)
            continue
        if metrics is not None and isinstance(metrics.get("config"), Mapping) and "folds" in metrics:
            jobs.append(metrics)
    return jobs


@contextlib.contextmanager
def _locked(path: Path):
    """An exclusive advisory lock on ``path`` (fcntl.flock) where the platform and file system have one."""
    try:
        import fcntl
    except ImportError:  # Windows: the content-addressed rename below still keeps a whole summary
        yield
        return
    with open(path, "a+b") as fh:
        try:
            fcntl.flock(fh, fcntl.LOCK_EX)
        except OSError:  # a file system without locks
            pass
        try:
            yield
        finally:
            with contextlib.suppress(OSError):
                fcntl.flock(fh, fcntl.LOCK_UN)


def write_sweep_hparams(sweep_dir: str | Path, *, metrics: Sequence[tuple[str, str]] = HPARAMS_METRICS) -> Path | None:
    """(Re)write the HParams experiment summary of the sweep folder ``sweep_dir`` from its jobs'
    metrics.json files (:func:`sweep_jobs`): the columns of ``tensorboard --logdir <sweep_dir>``.

    The summary is the only event file of ``<sweep_dir>/tb/hparams_<digest>/`` (digest = its
    content): written in a temporary folder, renamed into place, then the older ``hparams_*``
    folders are removed, under a lock on ``<sweep_dir>/tb/.lock``. Calling it again with the same
    finished jobs changes nothing; each job of a Hydra multirun calls it after writing its
    metrics.json, so the sweep's summary is complete once the last job is done. A running
    TensorBoard shows a new summary as a new run: reload the page.

    Returns the summary's run directory, or None when ``sweep_dir`` holds no finished job.
    """
    from tensorboard.plugins.hparams import metadata, plugin_data_pb2
    from torch.utils.tensorboard import SummaryWriter

    root = Path(sweep_dir)
    tb = root / TB_DIR
    if not root.is_dir():
        return None
    tb.mkdir(parents=True, exist_ok=True)
    with _locked(tb / ".lock"):
        jobs = sweep_jobs(root)
        if not jobs:
            return None
        experiment = sweep_experiment([job_hparams(m) for m in jobs], metrics)
        data = plugin_data_pb2.HParamsPluginData(experiment=experiment)
        digest = hashlib.sha256(data.SerializeToString(deterministic=True)).hexdigest()[:12]
        target = tb / f"{SWEEP_HPARAMS_PREFIX}{digest}"
        if not _event_files(target):
            tmp = tb / f".tmp-{digest}-{os.getpid()}-{uuid.uuid4().hex[:8]}"
            with SummaryWriter(log_dir=str(tmp)) as writer:
                writer.file_writer.add_summary(_hparams_summary(metadata.EXPERIMENT_TAG, data))
            try:
                if target.exists():
                    shutil.rmtree(target)
                os.replace(tmp, target)
            except OSError:  # another process put the same summary there first
                shutil.rmtree(tmp, ignore_errors=True)
        for old in tb.glob(f"{SWEEP_HPARAMS_PREFIX}*"):
            if old != target and old.is_dir():
                shutil.rmtree(old, ignore_errors=True)
    log.debug("%s: HParams summary of %d job(s): %s", root, len(jobs), [h.name for h in experiment.hparam_infos])
    return target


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
    directory per job under ``root_dir`` (``job_dirname``); finished jobs are reused. With
    ``tensorboard``, ``root_dir/tb`` gets the sweep's HParams summary (:func:`write_sweep_hparams`)."""
    root = Path(root_dir)
    outcomes = []
    for i, model_cfg in enumerate(model_cfgs):
        name = job_dirname(model_cfg)
        if progress:
            progress(f"[{i + 1}/{len(model_cfgs)}] {name}")
        outcomes.append(run_cv_job(corpus, model_cfg, run_dir=root / name, cv=cv, corpus_spec=corpus_spec,
                                   fit=fit, tensorboard=tensorboard, progress=None))
        if tensorboard:
            write_sweep_hparams(root)
        if progress:
            o = outcomes[-1]
            shown = f"pooled ppl {o.pooled_ppl:.4f}" if o.status == "ok" else f"FAILED ({o.metrics.get('error')})"
            progress(f"    {shown}{' (reused)' if o.reused else ''}")
    return outcomes


__all__ = ["CVSettings", "JobOutcome", "JobSpec", "run_jobs", "run_cv_job", "run_sweep", "grid", "job_dirname", "job_config",
           "read_finished", "log_to_tensorboard", "job_hparams", "sweep_experiment", "sweep_jobs",
           "write_sweep_hparams", "flatten", "corpus_fingerprint", "failure_kind", "record_job_error",
           "METRICS_FILE", "ERROR_FILE", "TB_DIR", "HPARAMS_METRICS"]
