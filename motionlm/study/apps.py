"""The logic of the Hydra apps ``experiments/sweep.py``, ``experiments/train.py``,
``experiments/compare.py`` (and the inputs of ``experiments/plan.py``), as plain functions of the
resolved configuration (a dict), so tests call them without Hydra."""

from __future__ import annotations

import json
import logging
import sys
import time
from pathlib import Path
from typing import Any, Callable, Mapping, NoReturn

from motionlm._io import atomic_write_json, provenance
from motionlm.errors import ConfigError
from motionlm.lm.factory import check_model_config, fit_scorer, load_scorer
from motionlm.lm.scoring import Scorer
from motionlm.planning.translation import TranslationModel
from motionlm.study.compare import CompareOutputs, scan_runs, write_comparison
from motionlm.study.data import CorpusSpec, load_corpus
from motionlm.study.jobs import (ERROR_FILE, FAILURE_ERROR, METRICS_FILE, TB_DIR, CVSettings, JobOutcome,
                                 failure_kind, record_job_error, run_cv_job, write_sweep_hparams)

log = logging.getLogger(__name__)


def _require(cfg: Mapping, key: str):
    if key not in cfg:
        raise ConfigError(f"configuration: missing key {key!r}")
    return cfg[key]


def tensorboard_sweep_dir(run_dir: str | Path, sweep_dir: str | Path | None, *, multirun: bool) -> Path | None:
    """The folder whose HParams summary a Hydra job keeps up to date: Hydra's sweep dir in a
    multirun, or when the job's run dir lies inside it (experiments/sweep.py's single runs go to
    ``<sweep dir>/single/``); else None."""
    if sweep_dir is None:
        return None
    sweep = Path(sweep_dir).resolve()
    if multirun or sweep in Path(run_dir).resolve().parents:
        return sweep
    return None


def _update_sweep_hparams(cfg: Mapping, sweep_dir: str | Path | None) -> None:
    if sweep_dir is not None and bool(cfg.get("tensorboard", True)):
        write_sweep_hparams(sweep_dir)


def sweep_job(cfg: Mapping, run_dir: str | Path, *, fit: Callable | None = None,
              progress: Callable[[str], None] | None = None, sweep_dir: str | Path | None = None) -> JobOutcome:
    """One job of experiments/sweep.py: cross-validate ``cfg['model']`` on ``cfg['corpus']``.

    Writes ``metrics.json`` (+ TensorBoard); a finished job of the same configuration is reused.
    With ``sweep_dir`` (the Hydra sweep folder) and ``tensorboard``, the sweep's HParams summary
    is rewritten afterwards (:func:`motionlm.study.jobs.write_sweep_hparams`).
    """
    spec = CorpusSpec.from_mapping(_require(cfg, "corpus"))
    cv_cfg = dict(_require(cfg, "cv"))
    cv = CVSettings(n_folds=int(cv_cfg.get("n_folds", 5)), fold_seed=cv_cfg.get("fold_seed"),
                    seed=int(_require(cfg, "seed")))
    corpus = load_corpus(spec)
    outcome = run_cv_job(corpus, dict(_require(cfg, "model")), run_dir=run_dir, cv=cv, corpus_spec=spec.to_dict(),
                         fit=fit, tensorboard=bool(cfg.get("tensorboard", True)), progress=progress or log.info)
    _update_sweep_hparams(cfg, sweep_dir)
    return outcome


def exit_failed(line: str, code: int = 1) -> NoReturn:
    """End a Hydra app after its run directory is written: ``line`` (one line) on stderr, exit ``code``."""
    print(" ".join(str(line).split()), file=sys.stderr, flush=True)
    sys.exit(code)


def recorded_sweep_job(cfg: Mapping, run_dir: str | Path, **kwargs: Any) -> JobOutcome:
    """:func:`sweep_job`, with any exception of the job recorded instead of raised
    (:func:`motionlm.study.jobs.record_job_error`: ``status: failed``, ``failure: error``, the
    exception's type and message). SRILM's refusals are failed folds inside a normal result
    (``failure_kind`` = ``"estimation"``). KeyboardInterrupt and SystemExit still propagate."""
    run_dir = Path(run_dir)
    try:
        outcome = sweep_job(cfg, run_dir, **kwargs)
    except Exception as exc:  # noqa: BLE001 -- every job failure is recorded, then reported
        log.error("%s: job failed: %s: %s", run_dir, type(exc).__name__, exc)
        model = cfg.get("model") if isinstance(cfg.get("model"), Mapping) else {}
        config = {"model": dict(model), "cv": dict(cfg.get("cv") or {}), "corpus": dict(cfg.get("corpus") or {})}
        path = record_job_error(run_dir, exc, kind=str(model.get("kind", "unknown")), config=config)
        metrics = json.loads(path.read_text(encoding="utf-8"))
        with_sweep = kwargs.get("sweep_dir")
        if with_sweep is not None and path.name == METRICS_FILE:
            _update_sweep_hparams(cfg, with_sweep)
        return JobOutcome(run_dir=run_dir, metrics=metrics, reused=False)
    stale = run_dir / ERROR_FILE
    if stale.exists():
        stale.unlink()
    return outcome


def sweep_failures(sweep_dir: str | Path, *, since: float | None = None) -> list[tuple[Path, str, str]]:
    """(run dir, failure kind, error) of every failed job below ``sweep_dir`` -- its metrics.json
    and error.json files, ``tb/`` skipped; with ``since`` (a time.time()), only the jobs run since
    then (their Hydra ``.hydra/`` folder or result file is that recent)."""
    root = Path(sweep_dir)
    out: dict[Path, tuple[str, str]] = {}
    if not root.is_dir():
        return []
    for path in sorted([*root.rglob(METRICS_FILE), *root.rglob(ERROR_FILE)]):
        if TB_DIR in path.relative_to(root).parts[:-1]:
            continue
        if since is not None:
            marks = [path, path.parent / ".hydra" / "overrides.yaml"]
            if not any(m.exists() and m.stat().st_mtime >= since - 1.0 for m in marks):
                continue
        try:
            m = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            out[path.parent] = (FAILURE_ERROR, f"unreadable {path.name} ({exc})")
            continue
        if not isinstance(m, dict) or "folds" not in m:
            continue
        kind = failure_kind(m)
        if kind is not None and (path.name == ERROR_FILE or path.parent not in out):
            out[path.parent] = (kind, str(m.get("error") or ""))
    return [(d, k, e) for d, (k, e) in sorted(out.items())]


def report_sweep(sweep_dir: str | Path, *, since: float | None = None, stream=None) -> int:
    """Print one line per failed job of the sweep (:func:`sweep_failures`) and a summary line;
    return the exit status: 1 when a job failed with an error other than SRILM's refusal, else 0."""
    stream = stream or sys.stderr
    failures = sweep_failures(sweep_dir, since=since)
    errors = [f for f in failures if f[1] == FAILURE_ERROR]
    for run_dir, kind, error in failures:
        label = "failed (SRILM)" if kind != FAILURE_ERROR else "FAILED"
        print(f"{run_dir}: {label}: {' '.join(error.split())}", file=stream)
    if failures:
        print(f"sweep {sweep_dir}: {len(failures)} job(s) failed, {len(errors)} of them not SRILM's refusal"
              + (" -> exit 1" if errors else ""), file=stream, flush=True)
    return 1 if errors else 0


class SweepExitCode:
    """Hydra callback of a multirun (conf/sweep.yaml ``hydra.callbacks``): after the last job, in
    the launching process (basic, joblib or submitit launcher alike), scan the sweep folder,
    print a line per job of this multirun that failed and exit 1 when one failed with an error
    other than SRILM's refusal. (The jobs themselves record failures and return, so one failed job
    never stops the others.) It has every hook of ``hydra.experimental.callback.Callback`` without
    subclassing it: the library never imports Hydra."""

    def __init__(self) -> None:
        self.start = time.time()

    def on_multirun_start(self, config: Any, **kwargs: Any) -> None:
        self.start = time.time()

    def on_multirun_end(self, config: Any, **kwargs: Any) -> None:
        sweep_dir = Path(str(config.hydra.runtime.cwd), str(config.hydra.sweep.dir))
        code = report_sweep(sweep_dir, since=self.start)
        if code:
            sys.exit(code)

    def on_run_start(self, config: Any, **kwargs: Any) -> None:
        pass

    def on_run_end(self, config: Any, **kwargs: Any) -> None:
        pass

    def on_job_start(self, config: Any, **kwargs: Any) -> None:
        pass

    def on_job_end(self, config: Any, job_return: Any = None, **kwargs: Any) -> None:
        pass

    def on_compose_config(self, config: Any, **kwargs: Any) -> None:
        pass


def model_description(model_cfg: Mapping, scorer: Scorer | None = None) -> dict:
    """The model a plan used, as it was used: a loaded ARPA file is ``{kind, source: arpa, arpa,
    order}`` (the order it was read with), a checkpoint ``{kind, source: checkpoint, checkpoint}``,
    a model fitted on the corpus ``{source: fitted}`` plus its configuration (null keys dropped)."""
    cfg = dict(model_cfg)
    order = getattr(scorer, "order", None)
    if cfg.get("arpa"):
        return {"kind": cfg.get("kind"), "source": "arpa", "arpa": str(cfg["arpa"]),
                "order": int(order) if order is not None else cfg.get("order")}
    if cfg.get("checkpoint"):
        desc = {"kind": cfg.get("kind"), "source": "checkpoint", "checkpoint": str(cfg["checkpoint"])}
        if order is not None:
            desc["order"] = int(order)
        return desc
    return {"source": "fitted", **{k: v for k, v in cfg.items() if v is not None and k not in ("arpa", "checkpoint")}}


def train_corpus_spec(corpus: str, *, seed: int = 0) -> CorpusSpec:
    """conf/train.yaml's ``corpus``: 'default' (seeded by ``corpus_seed``), a PoseCorpus ``.json``
    or an SRILM text file (any other name)."""
    if corpus == "default":
        return CorpusSpec(source="default", seed=seed)
    return CorpusSpec(source="json" if Path(corpus).suffix == ".json" else "srilm_text", path=str(corpus), seed=seed)


def train_job(cfg: Mapping, run_dir: str | Path, *, fit: Callable | None = None,
              progress: Callable[[str], None] | None = None, sweep_dir: str | Path | None = None) -> JobOutcome:
    """One job of experiments/train.py: cross-validate the neural ``cfg['model']`` (conf/train.yaml).

    The same job as :func:`sweep_job` (``run_cv_job`` with ``fit_scorer``: metrics.json, tb/, one
    ``fold<k>/`` per fold holding model.pt, last.pt and the fold's TensorBoard log, so a killed run
    resumes); the configuration reads ``corpus`` (see :func:`train_corpus_spec`), ``corpus_seed``,
    ``n_folds``, ``fold_seed`` and ``seed``, and ``provenance.json`` is written beside metrics.json.
    With ``sweep_dir`` (a multirun's folder), its HParams summary is rewritten afterwards.
    """
    for key in ("model", "seed", "n_folds"):
        if key not in cfg:
            raise ConfigError(f"train: the config lacks {key!r} (see conf/train.yaml)")
    if cfg["seed"] is None:
        raise ConfigError("train: seed must be an integer (seed: 0 in conf/train.yaml), got null")
    model_cfg = dict(cfg["model"])
    check_model_config(model_cfg)  # fail before any fold on a bad key
    spec = train_corpus_spec(str(cfg.get("corpus", "default")), seed=int(cfg.get("corpus_seed", 0)))
    cv = CVSettings(n_folds=int(cfg["n_folds"]), fold_seed=cfg.get("fold_seed"), seed=int(cfg["seed"]))
    outcome = run_cv_job(load_corpus(spec), model_cfg, run_dir=run_dir, cv=cv, corpus_spec=spec.to_dict(),
                         fit=fit, tensorboard=bool(cfg.get("tensorboard", True)), progress=progress or log.info)
    if not outcome.reused:
        atomic_write_json(Path(run_dir) / "provenance.json", outcome.metrics["provenance"])
    _update_sweep_hparams(cfg, sweep_dir)
    return outcome


def compare_runs(cfg: Mapping, out_dir: str | Path, *, root_dir: str | Path = ".") -> CompareOutputs:
    """experiments/compare.py: scan ``cfg['runs']`` (relative to ``root_dir``) and write the tables."""
    root = Path(root_dir)
    runs = [Path(p) if Path(p).is_absolute() else root / p for p in _require(cfg, "runs")]
    df = scan_runs(runs)
    if df.empty:
        raise ConfigError(f"compare: no model metrics.json under {', '.join(map(str, runs))}; "
                          "run experiments/sweep.py or experiments/train.py first")
    value = str(cfg.get("value", "pooled_ppl"))
    if cfg.get("corpus_sha256"):
        df = df[df["corpus_sha256"].fillna("").str.startswith(str(cfg["corpus_sha256"]))]
    outputs = write_comparison(df, out_dir, value=value, paper=bool(cfg.get("paper", True)),
                               figure=bool(cfg.get("figure", True)))
    tab = outputs.table
    best = tab.best if tab is not None else None
    metrics = {
        "kind": "compare", "status": "ok", "n_runs": int(len(df)),
        "n_failed": int((df["status"] != "ok").sum()),
        "best": ({"order": best[0], "column": best[1], "value": float(tab.values.loc[best[0], best[1]])}
                 if best else None),
        "files": {k: str(Path(v).name) for k, v in outputs.files.items()},
        "config": dict(cfg), "provenance": provenance(cfg.get("seed")),
    }
    atomic_write_json(Path(out_dir) / "metrics.json", metrics)
    return outputs


def plan_inputs(cfg: Mapping) -> tuple[Scorer, TranslationModel, object | None, str]:
    """experiments/plan.py's inputs: (scorer, translation model, catalogue or None, model kind) for a
    resolved conf/plan.yaml (``run_plan`` of motionlm.planning.run does the rest).

    The corpus is ``corpus.prepare_dir``'s corpus.json (its catalogue.json when present) or the
    default synthetic corpus of ``corpus.seed``; the model is loaded (``model.arpa`` or
    ``model.checkpoint``) or fitted on that corpus with ``seed``; the translation model is fitted
    on it as ``translation`` says.
    """
    from motionlm.corpus import PoseCorpus

    if cfg["corpus"]["prepare_dir"]:
        d = Path(str(cfg["corpus"]["prepare_dir"]))
        corpus = PoseCorpus.from_json(d / "corpus.json")
        catalogue = None
        if (d / "catalogue.json").exists():
            from motionlm.segmentation.shapes import ShapePoseCatalogue

            catalogue = ShapePoseCatalogue.load(d / "catalogue.json")
    else:
        from motionlm.prepare import default_corpus

        corpus, catalogue = default_corpus(int(cfg["corpus"]["seed"]))
    model_cfg = dict(cfg["model"])
    if model_cfg.get("arpa") or model_cfg.get("checkpoint"):
        scorer = load_scorer(model_cfg)
    else:
        scorer = fit_scorer(model_cfg, corpus.token_lists(), seed=int(cfg["seed"]))
    tcfg = cfg["translation"]
    reps = catalogue.representatives_ if catalogue is not None else None
    translation = TranslationModel(min_count=int(tcfg["min_count"]),
                                   geometric_estimate=bool(tcfg["geometric_estimate"])).fit(
        corpus, representatives=reps if tcfg["geometric_estimate"] else None)
    return scorer, translation, catalogue, str(model_cfg["kind"])


__all__ = ["sweep_job", "recorded_sweep_job", "sweep_failures", "report_sweep", "SweepExitCode", "exit_failed",
           "model_description", "train_job", "tensorboard_sweep_dir", "train_corpus_spec", "compare_runs", "plan_inputs"]
