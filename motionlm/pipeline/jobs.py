"""The jobs of the Hydra apps ``experiments/sweep.py``, ``experiments/train.py``,
``experiments/compare.py`` and the inputs of ``experiments/plan.py``: plain functions of the
resolved configuration (a dict of the app's schema, :mod:`motionlm.pipeline.schema`), so tests
call them without Hydra.

Models flow from training to planning. A sweep job and a training run cross-validate the model,
then fit the same configuration on the whole corpus and save it in ``<run dir>/model/``
(:func:`motionlm.lm.factory.fit_saved_model`: ``model.arpa`` or ``model.pt`` and ``model.json``).
``plan.py model.from_run=<run dir>`` plans with it (:func:`plan_inputs`), and ``compare.py``'s
metrics.json names the best job's run directory.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import sys
import time
from pathlib import Path
from typing import Any, Callable, Mapping, NoReturn

from motionlm._config import build
from motionlm._io import atomic_write_json, provenance
from motionlm.errors import ConfigError
from motionlm.lm.factory import (MODEL_JSON, check_model_config, fit_saved_model, fit_scorer, load_saved_model,
                                 load_scorer, saved_model_dir)
from motionlm.corpus import PoseCorpus
from motionlm.lm.scoring import Scorer
from motionlm.planning.translation import TranslationModel, fit_translation
from motionlm.study.compare import CompareOutputs, scan_runs, write_comparison
from motionlm.study.data import CorpusSpec, CVConfig, cached_corpus_and_catalogue, load_corpus, load_corpus_and_catalogue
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


def _cv_settings(cfg: Mapping) -> CVSettings:
    cv = build(CVConfig, _require(cfg, "cv"), where="cv")
    seed = _require(cfg, "seed")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ConfigError(f"seed must be an integer >= 0, got {seed!r}")
    return CVSettings(n_folds=cv.n_folds, fold_seed=cv.fold_seed, seed=seed)


def _job_model(cfg: Mapping) -> dict:
    model_cfg = dict(_require(cfg, "model"))
    for key in ("from_run", "arpa", "checkpoint"):
        if model_cfg.get(key):
            raise ConfigError(f"model.{key}={model_cfg[key]}: a saved model is for planning and sampling "
                              "(experiments/plan.py, sample.py); cross-validation fits the model on each fold")
    check_model_config(model_cfg)  # fail before any fold on a bad key
    return model_cfg


def sweep_job(cfg: Mapping, run_dir: str | Path, *, fit: Callable | None = None,
              progress: Callable[[str], None] | None = None, sweep_dir: str | Path | None = None) -> JobOutcome:
    """One job of experiments/sweep.py and experiments/train.py: cross-validate ``cfg['model']`` on
    ``cfg['corpus']`` with ``cfg['cv']`` and ``cfg['seed']`` (the schema's shape).

    Writes ``metrics.json`` (+ TensorBoard); a finished job of the same configuration is reused.
    With ``full_model`` (default true) the configuration is then fitted on the whole corpus and
    saved in ``run_dir/model/`` (once: a reused job keeps its saved model). With ``sweep_dir`` (the
    Hydra sweep folder) and ``tensorboard``, the sweep's HParams summary is rewritten afterwards
    (:func:`motionlm.study.jobs.write_sweep_hparams`).
    """
    spec = CorpusSpec.from_mapping(_require(cfg, "corpus"))
    cv = _cv_settings(cfg)
    model_cfg = _job_model(cfg)
    corpus = load_corpus(spec)
    outcome = run_cv_job(corpus, model_cfg, run_dir=run_dir, cv=cv, corpus_spec=spec.to_dict(),
                         fit=fit, tensorboard=bool(cfg.get("tensorboard", True)), progress=progress or log.info)
    if bool(cfg.get("full_model", True)) and outcome.status == "ok":
        ensure_full_model(corpus, model_cfg, run_dir, spec=spec, seed=cv.seed, fit=fit, progress=progress)
    _update_sweep_hparams(cfg, sweep_dir)
    return outcome


#: the folder of a run that holds its model fitted on the whole corpus
FULL_MODEL_DIR = "model"


def ensure_full_model(corpus, model_cfg: Mapping, run_dir: str | Path, *, spec: CorpusSpec, seed: int = 0,
                      fit: Callable | None = None, progress: Callable[[str], None] | None = None) -> Path:
    """``run_dir/model/``: the model ``model_cfg`` fitted on the whole ``corpus`` and saved
    (:func:`motionlm.lm.factory.fit_saved_model`), unless a saved model of the same configuration
    and corpus is there already. Returns the folder."""
    from motionlm.study.jobs import corpus_fingerprint

    out = Path(run_dir) / FULL_MODEL_DIR
    sha = corpus_fingerprint(corpus)
    existing = out / MODEL_JSON
    if existing.is_file():
        try:
            old = json.loads(existing.read_text(encoding="utf-8"))
            if old.get("config") == json.loads(json.dumps(dict(model_cfg))) and old.get("corpus_sha256") == sha:
                return out
        except (OSError, ValueError):
            pass
    (progress or log.info)(f"{Path(run_dir).name}: fitting the model on all {len(corpus)} motions -> {out}")
    fit_full_model(corpus, model_cfg, run_dir, spec=spec, seed=seed, fit=fit)
    return out


def fit_full_model(corpus, model_cfg: Mapping, run_dir: str | Path, *, spec: CorpusSpec, seed: int = 0,
                   fit: Callable | None = None) -> tuple[Scorer, dict]:
    """Fit ``model_cfg`` on the whole ``corpus`` and save it in ``run_dir/model/``, recording the
    corpus it was fitted on (its spec and sha256, which ``plan.py model.from_run`` checks).
    Returns (scorer, description of the saved files)."""
    from motionlm.study.jobs import corpus_fingerprint

    return fit_saved_model(model_cfg, corpus.token_lists(), Path(run_dir) / FULL_MODEL_DIR, seed=seed, fit=fit,
                           record={"corpus": spec.to_dict(), "corpus_sha256": corpus_fingerprint(corpus),
                                   "n_motions": len(corpus)})


def exit_failed(line: str, code: int = 1) -> NoReturn:
    """End a Hydra app after its run directory is written: ``line`` (one line) on stderr, exit ``code``."""
    print(" ".join(str(line).split()), file=sys.stderr, flush=True)
    sys.exit(code)


def one_line_errors(main: Callable) -> Callable:
    """An app's ``main`` (under ``@hydra.main``) whose user errors end it with one line and exit
    status 1 (:func:`exit_failed`) instead of a traceback: any :class:`motionlm.errors.MotionLMError`
    raised once the work has started (a file that does not read, a corpus too small for the folds).
    ``HYDRA_FULL_ERROR=1`` keeps the traceback (Hydra's own switch). Hydra finds the app's
    ``conf/`` through ``__wrapped__``."""
    import functools
    import os

    from motionlm.errors import MotionLMError

    @functools.wraps(main)
    def wrapped(cfg: Any) -> Any:
        try:
            return main(cfg)
        except MotionLMError as exc:
            if os.environ.get("HYDRA_FULL_ERROR") == "1":
                raise
            exit_failed(f"error: {type(exc).__name__}: {exc}")

    return wrapped


def _check_model_files(model: Any, where: str) -> None:
    if model is None:
        return
    get = model.get if isinstance(model, Mapping) else (lambda k, d=None: getattr(model, k, d))
    for key, what in (("arpa", "an ARPA back-off model file"), ("checkpoint", "a checkpoint file (model.pt)")):
        path = get(key)
        if path is not None and (path == "" or not Path(str(path)).is_file()):
            raise ConfigError(f"{where}.{key}={path!r}: no such file (give {what}, or null to fit the model)")
    run = get("from_run")
    if run is not None:
        if run == "":
            raise ConfigError(f"{where}.from_run='': give a run directory with a saved model, or null")
        saved_model_dir(run)  # ConfigError: no such directory, or no saved model there
    for name, component in (get("components") or {}).items():
        _check_model_files(component, f"{where}.components.{name}")


def check_inputs(typed: Any, app: str) -> None:
    """ConfigError now, before any work, for a file or folder a typed app config names that is
    not there: the corpus file (``corpus.source=srilm_text|json``) or prepare run directory (its
    corpus.json), the prepare app's ``data.path`` (data=folder), a model's ``arpa``, ``checkpoint``
    or ``from_run`` (a run with a saved model; the mixture's components too); in a
    cross-validation app (sweep, train) any saved model."""
    from motionlm._config import to_plain

    corpus = getattr(typed, "corpus", None)
    if isinstance(corpus, CorpusSpec) and corpus.source in ("srilm_text", "json") and not Path(corpus.path).is_file():
        raise ConfigError(f"corpus.path={corpus.path}: no such file (corpus.source={corpus.source} reads "
                          f"{'an SRILM text file' if corpus.source == 'srilm_text' else 'a PoseCorpus JSON file'})")
    if isinstance(corpus, CorpusSpec) and corpus.source == "prepare" and not (Path(corpus.path) / "corpus.json").is_file():
        raise ConfigError(f"corpus.path={corpus.path}: no corpus.json there (corpus.source=prepare takes the run "
                          "directory of experiments/prepare.py)")
    data = getattr(typed, "data", None)
    if getattr(data, "source", None) == "folder" and not Path(data.path).is_dir():
        raise ConfigError(f"data.path={data.path}: no such folder (data=folder reads every recording in a folder)")
    models = ({f"models.{k}": v for k, v in typed.models.items()} if hasattr(typed, "models")
              else {"model": getattr(typed, "model", None)})
    for where, model in models.items():
        if app in ("sweep", "train") and model is not None:
            _job_model({"model": to_plain(model)})
        _check_model_files(model, where)


def check_bool_overrides(cfg: Any, overrides: list[str]) -> None:
    """ConfigError for a command-line override that gives a boolean key an integer other than 0 or
    1 (``model.unk=2``): OmegaConf would take it as true. ``overrides``: Hydra's task overrides."""
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from omegaconf import BooleanNode, OmegaConf
    from omegaconf.errors import OmegaConfBaseException

    for o in OverridesParser.create().parse_overrides(list(overrides)):
        value = None if o.is_delete() or o.is_sweep_override() else o.value()
        if not isinstance(value, int) or isinstance(value, bool) or value in (0, 1):
            continue
        parent, _, last = o.key_or_group.rpartition(".")
        try:
            node = OmegaConf.select(cfg, parent, throw_on_missing=False) if parent else cfg
            node = node._get_node(int(last) if OmegaConf.is_list(node) else last) if OmegaConf.is_config(node) else None
        except (OmegaConfBaseException, ValueError):  # an unknown key or index: refused by the typed checks
            continue
        if isinstance(node, BooleanNode):
            raise ConfigError(f"{o.key_or_group}={value}: expected a boolean (true/false, yes/no, on/off or 0/1), "
                              "got an integer")


def app_config(cfg: Any, app: str, *, run_dir: str | Path | None = None, multirun: bool = False) -> Any:
    """The typed, checked config of an app (:func:`motionlm.pipeline.schema.typed_config`, then
    :func:`check_inputs`). A bad value ends the app with one line and exit status 1; in a multirun
    job (``multirun`` with its ``run_dir``) it is recorded as the job's failure instead
    (metrics.json ``failure: error``, so the sweep goes on and its SweepExitCode summary exits 1),
    and None is returned."""
    from motionlm.pipeline.schema import typed_config

    from hydra.core.hydra_config import HydraConfig

    try:
        if HydraConfig.initialized():
            check_bool_overrides(cfg, HydraConfig.get().overrides.task)
        typed = typed_config(cfg, app)
        check_inputs(typed, app)
        return typed
    except ConfigError as exc:
        if multirun and run_dir is not None:
            log.error("%s: configuration error: %s", run_dir, exc)
            record_job_error(Path(run_dir), exc, kind=_kind_of(cfg), config={"error": "configuration"})
            return None
        exit_failed(f"configuration error: {exc}")


def _checked_start(cfg: Any, app: str) -> tuple[Any, Path, bool]:
    """(typed config, Hydra run directory, whether this is a multirun job) at the start of an app;
    the typed config is None, after one line, where a multirun job's configuration is bad and
    recorded as its failure (:func:`app_config`)."""
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    hc = HydraConfig.get()
    run_dir = Path(hc.runtime.output_dir)
    multirun = hc.mode == RunMode.MULTIRUN
    typed = app_config(cfg, app, run_dir=run_dir, multirun=multirun)
    if typed is None:
        print(f"{run_dir}: failed (configuration error)")
    return typed, run_dir, multirun


def start_app_run(cfg: Any, app: str) -> tuple[Any, Path, dict] | None:
    """An app's (typed config, Hydra run directory, plain resolved config), with ``config.yaml``
    (the resolved config and its provenance) written into the run directory first: the start of
    experiments/plan.py, walk.py, sample.py and prepare.py. A bad value exits 1 with one line
    (:func:`app_config`); in a multirun it is recorded as the job's failure and None is returned
    (the app returns; the ``SweepExitCode`` callback of its conf/ exits 1 at the end)."""
    from omegaconf import OmegaConf

    from motionlm._io import atomic_write_text, provenance

    typed, run_dir, _ = _checked_start(cfg, app)
    if typed is None:
        return None
    atomic_write_text(run_dir / "config.yaml", OmegaConf.to_yaml(cfg, resolve=True) +
                      "# provenance: " + str(provenance(int(cfg.seed))) + "\n")
    return typed, run_dir, OmegaConf.to_container(cfg, resolve=True)


@dataclasses.dataclass(frozen=True)
class CVAppRun:
    """Where a job of experiments/sweep.py or train.py runs: its Hydra run directory, whether it
    is one job of a multirun, and the folder whose HParams summary it rewrites (or None)."""

    run_dir: Path
    multirun: bool
    sweep_dir: Path | None

    def report(self, outcome: JobOutcome) -> None:
        print(f"{self.run_dir}: {outcome.status} pooled ppl {outcome.pooled_ppl:.4f}"
              f"{' (reused)' if outcome.reused else ''}")


def cv_app_run(cfg: Any, app: str) -> CVAppRun | None:
    """The start of a cross-validation app (sweep, train) inside ``@hydra.main``: its config typed
    and checked (:func:`app_config`; None, after one line, when a multirun job's config is bad
    and recorded as its failure) and its run and sweep folders. The HParams summary is kept in
    Hydra's sweep folder in a multirun, or when the run lies inside it (sweep.py's single runs)."""
    from hydra.core.hydra_config import HydraConfig

    typed, run_dir, multirun = _checked_start(cfg, app)
    if typed is None:
        return None
    hc = HydraConfig.get()
    return CVAppRun(run_dir, multirun, tensorboard_sweep_dir(run_dir, Path(hc.runtime.cwd, hc.sweep.dir),
                                                             multirun=multirun))


def _kind_of(cfg: Any) -> str:
    try:
        return str(cfg["model"]["kind"])
    except (KeyError, TypeError, AttributeError):
        return "unknown"


def recorded_sweep_job(cfg: Mapping, run_dir: str | Path, *, job: Callable[..., JobOutcome] | None = None,
                       **kwargs: Any) -> JobOutcome:
    """:func:`sweep_job` (or ``job``: :func:`train_job`), with any exception of the job recorded instead of raised
    (:func:`motionlm.study.jobs.record_job_error`: ``status: failed``, ``failure: error``, the
    exception's type and message). SRILM's refusals are failed folds inside a normal result
    (``failure_kind`` = ``"estimation"``). KeyboardInterrupt and SystemExit still propagate."""
    run_dir = Path(run_dir)
    try:
        outcome = (job or sweep_job)(cfg, run_dir, **kwargs)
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
    subclassing it, so importing this module does not import Hydra."""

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


def train_job(cfg: Mapping, run_dir: str | Path, *, fit: Callable | None = None,
              progress: Callable[[str], None] | None = None, sweep_dir: str | Path | None = None) -> JobOutcome:
    """One job of experiments/train.py (conf/train.yaml, the sweep's shape: ``model``, ``corpus``,
    ``cv``, ``seed``): :func:`sweep_job` (metrics.json, tb/, one ``fold<k>/`` per fold holding
    model.pt, last.pt and the fold's TensorBoard log, so a killed run resumes; the model fitted on
    the whole corpus in ``model/``), and ``provenance.json`` beside metrics.json."""
    outcome = sweep_job(cfg, run_dir, fit=fit, progress=progress, sweep_dir=sweep_dir)
    if not outcome.reused:
        atomic_write_json(Path(run_dir) / "provenance.json", outcome.metrics["provenance"])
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
                               figure=bool(cfg.get("figure", True)), significance=bool(cfg.get("significance", True)),
                               seed=int(cfg.get("seed") or 0))
    tab = outputs.table
    best = tab.best if tab is not None else None
    ok = df[df["status"] == "ok"].sort_values([value, "label"], kind="stable")
    best_run = None
    if not ok.empty:
        r = ok.iloc[0]
        model_dir = Path(str(r["run_dir"])) / FULL_MODEL_DIR
        best_run = {"run_dir": str(r["run_dir"]), "label": str(r["label"]), "kind": str(r["kind"]),
                    value: float(r[value]), "saved_model": (model_dir / MODEL_JSON).is_file()}
    planning = None
    if cfg.get("planning"):
        planning = compare_planning(df, outputs.models, out_dir, cfg.get("planning_suite") or {})
    metrics = {
        "kind": "compare", "status": "ok", "n_runs": int(len(df)),
        "planning_quality": planning,
        "n_failed": int((df["status"] != "ok").sum()),
        "best": ({"order": best[0], "column": best[1], "value": float(tab.values.loc[best[0], best[1]])}
                 if best else None),
        "best_run": best_run,
        "significance": dict(outputs.verdicts),
        "files": {k: str(Path(v).name) for k, v in outputs.files.items()},
        "config": dict(cfg), "provenance": provenance(cfg.get("seed")),
    }
    atomic_write_json(Path(out_dir) / "metrics.json", metrics)
    return dataclasses.replace(outputs, best_run=best_run)


def _unflatten(flat: Mapping[str, object], prefix: str) -> dict:
    """{'model.order': 3, 'model.components.ngram.order': 4} -> {'order': 3, 'components': {'ngram': {'order': 4}}}."""
    out: dict = {}
    for key, value in flat.items():
        if not key.startswith(prefix):
            continue
        parts = key[len(prefix):].split(".")
        node = out
        for part in parts[:-1]:
            node = node.setdefault(part, {})
        node[parts[-1]] = value
    return out


def compare_planning(df, models, out_dir: str | Path, settings: Mapping) -> dict:
    """compare.py planning=true: the models of the comparison (the best n-gram and every neural
    model, each by its configuration) refitted on fold 0's training motions of their corpus and
    planned on the suite (:func:`motionlm.study.planning_quality.planning_quality`);
    planning_quality.{csv,md} in ``out_dir``. Returns its summary for metrics.json."""
    from motionlm.study.compare import frame_to_markdown
    from motionlm.study.jobs import read_finished
    from motionlm.study.options import PlanningQualitySettings
    from motionlm.study.planning_quality import planning_quality

    st = build(PlanningQualitySettings, dict(settings), where="planning_suite")
    ok = models[models["status"] == "ok"]
    if ok.empty:
        raise ConfigError("compare planning=true: no finished model to plan with")
    cfgs, specs = {}, set()
    for _, r in ok.iterrows():
        m = read_finished(r["run_dir"]) or {}
        flat = dict(m.get("config") or {})
        cfgs[str(r["model"])] = {k: v for k, v in _unflatten(flat, "model.").items()
                                 if k not in ("from_run", "checkpoint", "resume")}
        specs.add(tuple(sorted((k, v) for k, v in _unflatten(flat, "corpus.").items() if k != "sha256")))
    if len(specs) != 1:
        raise ConfigError(f"compare planning=true: the models were fitted on {len(specs)} different corpora; "
                          "compare one corpus at a time (corpus_sha256=<prefix>)")
    recorded = dict(next(iter(specs)))  # corpus.n_motions there is the corpus's size, a spec field only for synthetic
    spec = CorpusSpec.from_mapping({k: v for k, v in recorded.items() if k in ("source", "path", "seed")
                                    or (k == "n_motions" and recorded.get("source") == "synthetic")})
    corpus, catalogue = load_corpus_and_catalogue(spec)
    mixture = None
    if st.judge == "mixture":
        ng = next((c for c in cfgs.values() if c.get("kind") == "ngram"), None)
        lstm = next((c for c in cfgs.values() if c.get("kind") == "lstm"), None)
        if ng is None or lstm is None:
            raise ConfigError("planning_suite.judge=mixture: the comparison needs an n-gram and an LSTM run")
        mixture = {"kind": "mixture", "weights": "em", "components": {"ngram": ng, "lstm": lstm}}
    table, _plans = planning_quality(corpus, catalogue, cfgs, out_dir, settings=st, judge_mixture=mixture,
                                     progress=lambda s: log.info("%s", s))
    from motionlm._io import atomic_write_text

    ppl = {str(r["model"]): r["pooled_ppl"] for _, r in ok.iterrows()}
    shown = table.assign(pooled_ppl=[ppl.get(str(m)) for m in table["model"]])
    atomic_write_text(Path(out_dir) / "planning_quality.md", frame_to_markdown(
        shown, columns=["model", "pooled_ppl", *[c for c in table.columns if c != "model"]]) +
        f"\nJudge: {table.attrs['judge']}. pooled_ppl: the model's cross-validated perplexity (mean over its "
        "seeds). Tasks: planning_tasks.csv; every plan: planning_plans.csv.\n")
    return {"file": "planning_quality.csv", "judge": table.attrs["judge"],
            "rows": json.loads(table.to_json(orient="records"))}


def model_inputs(cfg: Mapping) -> tuple[Scorer, PoseCorpus, object | None, dict]:
    """The model an app config names, with its corpus: (scorer, corpus, catalogue or None, the
    model as used), for plan.py and sample.py.

    The model is, in this order: the model a run saved (``model.from_run``: a train, sweep-job or
    reproduce run directory); a file (``model.arpa`` / ``model.checkpoint``); or the model fitted on
    the corpus with ``seed``. The corpus (``corpus``, the sweep's shape; ``source: prepare`` reads a
    prepare run's corpus.json and catalogue.json) gives the translation model and the catalogue.
    With ``from_run`` the corpus is the one the model was fitted on (model.json records it); a
    ``corpus`` that names another one is refused.
    """
    model_cfg = dict(cfg["model"])
    spec = CorpusSpec.from_mapping(cfg.get("corpus") or {})
    if model_cfg.get("from_run"):
        scorer, record = load_saved_model(model_cfg["from_run"])
        trained_on = CorpusSpec.from_mapping(record.get("corpus") or {})
        if spec != CorpusSpec() and spec != trained_on:
            raise ConfigError(f"model.from_run={model_cfg['from_run']}: that model was fitted on the corpus "
                              f"{trained_on.to_dict()}, but corpus= names {spec.to_dict()}; drop the corpus "
                              "overrides (the run's corpus is used) or fit the model on that corpus")
        spec = trained_on
        used = {"source": "run", "from_run": str(model_cfg["from_run"]),
                "model_dir": str(saved_model_dir(model_cfg["from_run"]).resolve()),
                **dict(record.get("model") or {}), "config": record.get("config")}
    corpus, catalogue = cached_corpus_and_catalogue(spec, corpus_cache_dir(cfg))
    if model_cfg.get("from_run"):
        sha = record.get("corpus_sha256")
        if sha:
            from motionlm.study.jobs import corpus_fingerprint

            if corpus_fingerprint(corpus) != sha:
                raise ConfigError(f"model.from_run={model_cfg['from_run']}: the corpus {spec.to_dict()} no longer "
                                  "gives the sentences that model was fitted on (another version of the "
                                  "generator or of the files?); refit it")
    elif model_cfg.get("arpa") or model_cfg.get("checkpoint"):
        scorer = load_scorer(model_cfg)
        used = model_description(model_cfg, scorer)
    else:
        scorer = fit_scorer(model_cfg, corpus.token_lists(), seed=int(cfg["seed"]))
        used = model_description(model_cfg, scorer)
    return scorer, corpus, catalogue, used


def corpus_cache_dir(cfg: Mapping) -> str | None:
    """Where an app keeps generated corpora (``paths.cache_dir``; None, no cache, where it is null or absent)."""
    paths = cfg.get("paths") or {}
    return paths.get("cache_dir") or None


def plan_inputs(cfg: Mapping) -> tuple[Scorer, TranslationModel, object | None, dict]:
    """experiments/plan.py's inputs: (scorer, translation model, catalogue or None, the model as
    used) for a resolved conf/plan.yaml (:func:`motionlm.pipeline.plan.run_plan` does the rest):
    :func:`model_inputs`, and the translation model of its corpus."""
    scorer, corpus, catalogue, used = model_inputs(cfg)
    translation = fit_translation(corpus, cfg.get("translation"),
                                  representatives=catalogue.representatives_ if catalogue is not None else None)
    return scorer, translation, catalogue, used


__all__ = ["sweep_job", "recorded_sweep_job", "sweep_failures", "report_sweep", "SweepExitCode", "exit_failed",
           "model_description", "train_job", "tensorboard_sweep_dir", "compare_runs", "plan_inputs", "model_inputs", "ensure_full_model",
           "FULL_MODEL_DIR", "app_config", "check_inputs", "check_bool_overrides", "one_line_errors", "fit_full_model", "CVAppRun", "cv_app_run"]
