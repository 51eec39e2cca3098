"""The typed configuration of every app: one dataclass per app, built from the library's own
dataclasses, registered in Hydra's ConfigStore as structured configs.

Each ``conf/<app>.yaml`` starts from its schema (``defaults: [<app>_schema, _self_, ...]``), and
so does each option of the polymorphic groups: ``conf/model/<kind>.yaml``
(:mod:`motionlm.lm.config`), ``conf/planner/<strategy>.yaml`` (:mod:`motionlm.planning.options`)
and ``conf/data/*.yaml`` (:class:`motionlm.prepare.SyntheticData`,
:class:`~motionlm.prepare.RecordedData`, :class:`~motionlm.prepare.FolderData`). The YAML files hold only what differs from the
dataclass defaults, so the defaults live in one place (tests/test_config_schema.py composes every
app and compares).

When Hydra composes a config:

- a wrong type (``model.order=3.5``, ``model.interpolate=maybe``) fails with Hydra's message;
- so does an unknown key, ``+model.bogus=1`` included;
- :func:`typed_config` then builds the real, frozen dataclasses, whose checks refuse an
  out-of-range value (``model.order=0``, ``cv.n_folds=1``). The app prints one line and exits 1.

:func:`register` stores the schemas and the paper's tasks, and sets ``$PROJECT_ROOT`` (the
project root) unless it is set. So every app reads ``conf/`` and ``../shared``, and writes under
``outputs/``, from any working directory. Import this module (or call ``register()``) before composing a config with Hydra's
compose API.
"""

from __future__ import annotations

import copy
import os
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import Any, Mapping

from hydra.core.config_store import ConfigNode

from motionlm._config import check_known, instantiate, to_real, twin
from motionlm.errors import ConfigError
from motionlm.lm.config import MODEL_CONFIGS
from motionlm.study.options import PlanningQualitySettings
from motionlm.planning.options import PLANNER_OPTIONS
from motionlm.planning.events import SceneEvent
from motionlm.planning.task import Task
from motionlm.planning.translation import TranslationSettings
from motionlm.pipeline.prepare import PrepareConfig
from motionlm.prepare import FolderData, RecordedData, SyntheticData
from motionlm.study.data import CorpusSpec, CVConfig

#: the environment variable that overrides the project root (where conf/, outputs/ and ../shared are)
ROOT_ENV = "PROJECT_ROOT"


def project_root() -> Path:
    """The project root: ``$PROJECT_ROOT`` if set, else the folder holding ``conf/`` above this
    package (an editable install, the repository), else the working directory."""
    env = os.environ.get(ROOT_ENV)
    if env:
        return Path(env).resolve()
    here = Path(__file__).resolve().parents[2]
    if (here / "conf").is_dir():
        return here
    return Path.cwd()


@dataclass(frozen=True, kw_only=True)
class Paths:
    """Where things are: the project root, this run's output directory and the shared folder."""

    root_dir: str = "${oc.env:PROJECT_ROOT}"  # register() sets it: the project root, from any working directory
    output_dir: str = "${hydra:runtime.output_dir}"
    shared_dir: str = "${paths.root_dir}/../shared"
    # generated corpora, kept by the hash of their config and code (motionlm.study.data.cached_corpus_and_catalogue);
    # null: regenerate every time
    cache_dir: str | None = "${paths.root_dir}/outputs/cache"


def _seed(value: Any, what: str = "seed") -> None:
    if value < 0:
        raise ConfigError(f"{what} must be >= 0, got {value}")


@dataclass(frozen=True, kw_only=True)
class CVJobApp:
    """What a cross-validation app sets: the model, its seed (fold k trains with seed + k), the
    corpus and the folds, TensorBoard, and ``full_model``: also fit the model on the whole corpus
    and save it in the run's ``model/`` folder (``plan.py model.from_run=<run>``)."""

    paths: Paths = field(default_factory=Paths)
    model: Any = None
    seed: int = 0
    corpus: CorpusSpec = field(default_factory=CorpusSpec)
    cv: CVConfig = field(default_factory=CVConfig)
    tensorboard: bool = True
    full_model: bool = True

    def __post_init__(self) -> None:
        _seed(self.seed)


@dataclass(frozen=True, kw_only=True)
class SweepApp(CVJobApp):
    """experiments/sweep.py: one model configuration cross-validated (one job); ``-m`` sweeps.
    sweep_name names the folder outputs/sweep/<sweep_name>/."""

    sweep_name: str = "default"

    def __post_init__(self) -> None:
        super().__post_init__()
        if not self.sweep_name or "/" in self.sweep_name:
            raise ConfigError(f"sweep_name must be a non-empty folder name, got {self.sweep_name!r}")


@dataclass(frozen=True, kw_only=True)
class TrainApp(CVJobApp):
    """experiments/train.py: a cross-validated model (neural by default), and the same model
    fitted on the whole corpus, saved for the planner."""


@dataclass(frozen=True, kw_only=True)
class FigureSettings:
    """plan.png: whether the app draws it (``enabled``; false skips the figure and matplotlib's
    import, about a second of the app's start, for scripted runs that read plan.json only) and the
    horizontal stretch of the walk axis."""

    enabled: bool = True
    x_stretch: float = 3.0

    def __post_init__(self) -> None:
        if not self.x_stretch > 0:
            raise ConfigError(f"figure.x_stretch must be > 0, got {self.x_stretch}")


@dataclass(frozen=True, kw_only=True)
class _PlanningApp:
    """What the planning apps share: the task, the planner, the model and its corpus."""

    paths: Paths = field(default_factory=Paths)
    task: Task
    planner: Any = None
    model: Any = None
    seed: int = 0
    corpus: CorpusSpec = field(default_factory=CorpusSpec)
    translation: TranslationSettings = field(default_factory=TranslationSettings)

    def __post_init__(self) -> None:
        _seed(self.seed)


@dataclass(frozen=True, kw_only=True)
class PlanApp(_PlanningApp):
    """experiments/plan.py: plan ``task`` with ``model`` (fitted on ``corpus``, loaded from a file,
    or ``model.from_run=DIR``: the full-corpus model a train, sweep or reproduce run saved);
    ``motion=true`` also writes the plan's synthesised whole-body motion (motionlm.synthesis)."""

    figure: FigureSettings = field(default_factory=FigureSettings)
    tensorboard: bool = True
    motion: bool = False  # also synthesise the plan's whole-body motion (motion.trc/json/bvh/gif)


#: the walk demo's default events on paper task 1 (right-hand support 1-3 m): the handrail ends
#: 0.5 m early, seen at 1.5 m; a table appears on the left at 4.0-5.0 m, seen at 3.2 m
DEFAULT_WALK_EVENTS: tuple[SceneEvent, ...] = (
    SceneEvent(at_m=1.5, kind="window_ends", limb="RH", early_m=0.5, label="the handrail ends 0.5 m early"),
    SceneEvent(at_m=3.2, kind="window_added", limb="LH", start_m=4.0, end_m=5.0, surface="table",
               label="a table appears on the left at 4-5 m"),
)


@dataclass(frozen=True, kw_only=True)
class WalkApp(_PlanningApp):
    """experiments/walk.py: a receding-horizon walk of ``task`` (motionlm.pipeline.walk): plan,
    execute pose by pose, re-plan at every pose (``replan_every_pose``) and where the scene changes
    (``events``: motionlm.planning.events.SceneEvent); ``motion`` writes the executed walk's
    whole-body motion and its animation with the events marked."""

    events: tuple[SceneEvent, ...] = DEFAULT_WALK_EVENTS
    replan_every_pose: bool = True
    motion: bool = True
    animation: bool = True

    def __post_init__(self) -> None:
        super().__post_init__()
        end_m = self.task.distance_m  # an event the walk never reaches would be silently ignored
        for e in sorted(self.events, key=lambda e: e.at_m):
            if e.at_m >= end_m:
                raise ConfigError(f"events: the event at at_m={e.at_m:g} m ({e.describe()}) is never seen: the walk "
                                  f"ends at {end_m:g} m (task {self.task.name}.distance_m"
                                  f"{' plus the walk_extended events before it' if end_m != self.task.distance_m else ''})")
            if e.kind == "walk_extended":
                end_m += e.extra_m


@dataclass(frozen=True, kw_only=True)
class SampleApp:
    """experiments/sample.py: ``n`` sentences sampled from ``model`` (``model.from_run=DIR``, a file,
    or fitted on ``corpus``) with ``seed`` and ``temperature`` (each cut at ``max_length`` poses),
    compared with the model's corpus (motionlm.pipeline.sample)."""

    paths: Paths = field(default_factory=Paths)
    model: Any = None
    seed: int = 0
    corpus: CorpusSpec = field(default_factory=CorpusSpec)
    n: int = 1000
    temperature: float = 1.0
    max_length: int = 200
    figure: bool = True

    def __post_init__(self) -> None:
        _seed(self.seed)
        if self.n < 1:
            raise ConfigError(f"n must be >= 1, got {self.n}")
        if not (self.temperature > 0 and self.temperature == self.temperature and self.temperature != float("inf")):
            raise ConfigError(f"temperature must be a finite number > 0, got {self.temperature}")
        if self.max_length < 1:
            raise ConfigError(f"max_length must be >= 1, got {self.max_length}")


COMPARE_VALUES = ("pooled_ppl", "mean_ppl")


@dataclass(frozen=True, kw_only=True)
class CompareApp:
    """experiments/compare.py: scan run folders into the Table II layout.

    runs: folders (or metrics.json files) relative to the project root. value: pooled_ppl (the
    paper's combined perplexity) | mean_ppl. corpus_sha256: restrict to one corpus (a prefix of its
    fingerprint). paper: the paper's values beside ours. figure: table2_heatmap.png.
    """

    paths: Paths = field(default_factory=Paths)
    seed: int = 0
    runs: tuple[str, ...] = ("outputs/sweep",)
    value: str = "pooled_ppl"
    corpus_sha256: str | None = None
    paper: bool = True
    figure: bool = True
    significance: bool = True  # significance.{csv,md}: paired bootstrap CI and permutation p per model pair
    planning: bool = False  # planning_quality.csv: each model's plans of a seeded task suite, judged
    planning_suite: PlanningQualitySettings = field(default_factory=PlanningQualitySettings)

    def __post_init__(self) -> None:
        if self.value not in COMPARE_VALUES:
            raise ConfigError(f"value must be one of {COMPARE_VALUES}, got {self.value!r}")
        if not self.runs:
            raise ConfigError("runs: give at least one folder to scan")


#: the models of the reproduce job (``models.<name>``, each of kind ``<name>``)
REPRODUCE_MODELS = ("ngram", "lstm", "transformer")
REPRODUCE_STAGES = ("table1", "table2", "plans", "neural", "sampling", "planning", "learning_curve")


@dataclass(frozen=True, kw_only=True)
class Table2Settings:
    """The Table II grid: orders x smoothing (the paper's), optionally x interpolate / cutoffs."""

    orders: tuple[int, ...] = (2, 3, 4, 5, 6)
    smoothing: tuple[str, ...] = ("gt", "kn", "wb")
    interpolate: Any = None  # e.g. [false, true] to add interpolated variants
    cutoffs: Any = None  # e.g. [default, none]
    value: str = "pooled_ppl"

    def __post_init__(self) -> None:
        if not self.orders or any(not 1 <= o <= 9 for o in self.orders):
            raise ConfigError(f"table2.orders must be orders 1..9, got {list(self.orders)}")
        if not self.smoothing:
            raise ConfigError("table2.smoothing: give at least one smoothing method")
        if self.value not in COMPARE_VALUES:
            raise ConfigError(f"table2.value must be one of {COMPARE_VALUES}, got {self.value!r}")


@dataclass(frozen=True, kw_only=True)
class PlansSettings:
    """The plans stage: the paper's tasks (1, 2, 3) and the translation model."""

    tasks: tuple[int, ...] = (1, 2, 3)
    translation: TranslationSettings = field(default_factory=TranslationSettings)

    def __post_init__(self) -> None:
        from motionlm.paper import PAPER_TASKS

        bad = [t for t in self.tasks if t not in PAPER_TASKS]
        if bad:
            raise ConfigError(f"plans.tasks: the paper has tasks {sorted(PAPER_TASKS)}, got {bad}")


@dataclass(frozen=True, kw_only=True)
class NeuralStageSettings:
    """The neural stage: ``overrides`` applied to every neural model of this job (conf/model's
    sizes and epochs, with early stopping, train in seconds per fold), and whether to add the EM
    mixture of the best n-gram and the LSTM."""

    overrides: dict[str, Any] = field(default_factory=lambda: {"progress": False, "num_threads": 1})
    mixture: bool = True
    seeds: int = 3  # each model that draws numbers is trained with seeds seed .. seed + seeds - 1
    workers: int = 2  # processes that train those jobs side by side (1: in the job's own process)

    def __post_init__(self) -> None:
        if self.seeds < 1:
            raise ConfigError(f"neural.seeds must be >= 1, got {self.seeds}")
        if self.workers < 1:
            raise ConfigError(f"neural.workers must be >= 1, got {self.workers}")


@dataclass(frozen=True, kw_only=True)
class SamplingSettings:
    """The sampling stage: ``n`` sentences per model (fold 0's models), ``temperature``, cut at
    ``max_length`` poses, compared with fold 0's held-out motions."""

    n: int = 1000
    temperature: float = 1.0
    max_length: int = 200

    def __post_init__(self) -> None:
        if self.n < 1 or self.max_length < 1 or not 0 < self.temperature < float("inf"):
            raise ConfigError(f"sampling: n and max_length must be >= 1 and temperature a finite number > 0, got {self}")


@dataclass(frozen=True, kw_only=True)
class LearningCurveSettings:
    """The learning curve: corpus sizes, folds per size, seeds per neural model, per-size settings
    of the neural models (none by default: every point trains to early-stopping convergence),
    worker processes, and the catalogue: ``largest`` (fitted once on the largest corpus, the
    smaller ones its nested subsets: one vocabulary at every size) or ``per_size`` (each corpus
    tokenised by its own catalogue, as a lab with that much data would). The main job's default is
    a reduced curve (its 10-minute budget); ``experiment=learning_curve`` runs the full one."""

    sizes: tuple[int, ...] = (140, 280)
    n_folds: Any = 3  # {size: k} or one k
    neural_overrides: dict[int, Any] = field(default_factory=dict)
    seeds: int = 2
    workers: int = 2
    catalogue: str = "largest"

    def __post_init__(self) -> None:
        if self.seeds < 1 or self.workers < 1:
            raise ConfigError(f"learning_curve.seeds and workers must be >= 1, got {self.seeds}, {self.workers}")
        if self.catalogue not in ("largest", "per_size"):
            raise ConfigError(f"learning_curve.catalogue must be largest or per_size, got {self.catalogue!r}")
        if not self.sizes or any(n < 2 for n in self.sizes):
            raise ConfigError(f"learning_curve.sizes must be corpus sizes >= 2, got {list(self.sizes)}")
        folds = self.n_folds if isinstance(self.n_folds, Mapping) else {"every size": self.n_folds}
        bad = {n: k for n, k in folds.items() if isinstance(k, bool) or not isinstance(k, int) or k < 2}
        if bad:
            raise ConfigError(f"learning_curve.n_folds must be an integer >= 2 (or one per size), got {bad}")


@dataclass(frozen=True, kw_only=True)
class ReproduceApp:
    """experiments/reproduce.py, the main job: the stages ``stages`` into one run directory."""

    paths: Paths = field(default_factory=Paths)
    models: dict[str, Any] = field(default_factory=dict)
    planner: Any = None
    seed: int = 0
    stages: tuple[str, ...] = REPRODUCE_STAGES
    corpus: CorpusSpec = field(default_factory=CorpusSpec)
    cv: CVConfig = field(default_factory=CVConfig)
    tensorboard: bool = True
    table2: Table2Settings = field(default_factory=Table2Settings)
    plans: PlansSettings = field(default_factory=PlansSettings)
    neural: NeuralStageSettings = field(default_factory=NeuralStageSettings)
    learning_curve: LearningCurveSettings = field(default_factory=LearningCurveSettings)
    sampling: SamplingSettings = field(default_factory=SamplingSettings)
    planning: PlanningQualitySettings = field(default_factory=PlanningQualitySettings)

    def __post_init__(self) -> None:
        _seed(self.seed)
        bad = sorted(set(self.stages) - set(REPRODUCE_STAGES))
        if bad:
            raise ConfigError(f"stages: unknown stage(s) {bad}; known: {list(REPRODUCE_STAGES)}")
        if not self.stages:
            raise ConfigError(f"stages=[]: give at least one stage of {list(REPRODUCE_STAGES)}")
        unknown = sorted(set(self.models) - set(REPRODUCE_MODELS))
        if unknown:
            raise ConfigError(f"models: unknown model(s) {unknown}; the reproduce job trains {list(REPRODUCE_MODELS)} "
                              "(conf/reproduce.yaml's defaults list: model@models.<name>=<name>)")
        for name, model in self.models.items():
            if model is not None and getattr(model, "kind", None) != name:
                raise ConfigError(f"models.{name}: expected the {name} configuration (model@models.{name}={name}), "
                                  f"got {getattr(model, 'kind', model)!r}")


@dataclass(frozen=True, kw_only=True)
class PrepareApp(PrepareConfig):
    """experiments/prepare.py: :class:`motionlm.pipeline.prepare.PrepareConfig` and the paths."""

    paths: Paths = field(default_factory=Paths)


#: config name -> its app schema
APPS: dict[str, type] = {"sweep": SweepApp, "train": TrainApp, "plan": PlanApp, "walk": WalkApp, "compare": CompareApp,
                         "reproduce": ReproduceApp, "prepare": PrepareApp,
                         "sample": SampleApp}

#: group -> {option name of its schema: dataclass}; conf/<group>/<option>.yaml starts from it
GROUP_SCHEMAS: dict[str, dict[str, type]] = {
    "model": {f"{kind}_schema": cls for kind, cls in MODEL_CONFIGS.items()},
    "planner": {f"{name}_schema": cls for name, cls in PLANNER_OPTIONS.items()},
    "data": {"synthetic_schema": SyntheticData, "recorded_schema": RecordedData, "folder_schema": FolderData},
    "paths": {"paths_schema": Paths},
}

_REGISTERED = False


class _LazyConfigNode(ConfigNode):
    """A ConfigStore entry whose ``node`` (the OmegaConf form of ``make()``) is built on first read,
    once per process: the copies Hydra makes of the store (a deep copy per composition, a shallow
    one per load) share it, and it is never handed out (``ConfigStore.load`` deep-copies it)."""

    def __init__(self, name: str, make: Any, group: str | None) -> None:  # not the dataclass __init__
        self.__dict__.update(name=f"{name}.yaml", group=group, package=None, provider=None, _make=make, _built=[])

    @property  # type: ignore[override]
    def node(self) -> Any:
        if "_own" in self.__dict__:  # ConfigStore.load sets its copy's node to a deep copy
            return self.__dict__["_own"]
        if not self._built:
            from omegaconf import OmegaConf

            self._built.append(OmegaConf.structured(self._make()))
        return self._built[0]

    @node.setter
    def node(self, value: Any) -> None:
        self.__dict__["_own"] = value

    def __deepcopy__(self, memo: dict) -> "_LazyConfigNode":
        out = copy.copy(self)
        if "_own" in self.__dict__:
            out.__dict__["_own"] = copy.deepcopy(self.__dict__["_own"], memo)
        return out


def _lazy_store(cs: Any, name: str, make: Any, group: str | None = None) -> None:
    """``cs.store(name=name, node=make(), group=group)`` (``make`` picklable: a launcher ships the
    store to its workers) with the OmegaConf conversion deferred to
    the node's first load (:class:`_LazyConfigNode`): converting every schema costs 0.35-0.6 s (the
    data group alone ~0.15 s), and, as Hydra deep-copies the whole store for each of its two
    compositions, copying them all cost as much again; an app converts only the few its defaults
    list names (the plan app: its own, the model, the planner, the paths and a task).
    ``tests/test_config_schema.py`` composes every app through them."""
    cur = cs.repo
    for part in (group.split("/") if group else ()):
        cur = cur.setdefault(part, {})
    cur[f"{name}.yaml"] = _LazyConfigNode(name, make, group)


def register() -> None:
    """Store every schema in Hydra's ConfigStore, and the paper's tasks as the ``task`` options
    ``paper_task1..3``; set ``$PROJECT_ROOT`` to :func:`project_root` unless it is set (child
    processes of any launcher inherit it, so ``paths.root_dir`` and the run directories below it
    are the same from any working directory). Idempotent; called on import of this module. Each
    schema is converted to an OmegaConf node when Hydra first loads it (:func:`_lazy_store`), so
    registering costs an app only the schemas its config uses."""
    global _REGISTERED
    if _REGISTERED:
        return
    from hydra.core.config_store import ConfigStore

    from motionlm.paper import PAPER_TASKS

    os.environ.setdefault(ROOT_ENV, str(project_root()))
    cs = ConfigStore.instance()
    for name, cls in APPS.items():
        _lazy_store(cs, f"{name}_schema", partial(twin, cls))
    for group, options in GROUP_SCHEMAS.items():
        for name, cls in options.items():
            _lazy_store(cs, name, partial(twin, cls), group=group)
    for k, task in PAPER_TASKS.items():
        _lazy_store(cs, f"paper_task{k}", partial(dict, task), group="task")
    _REGISTERED = True


def typed_config(cfg: Any, app: str) -> Any:
    """The real, checked app config of a composed Hydra config (``paths`` left out): every
    structured node instantiated (its dataclass's range checks run). Raises ConfigError."""
    from omegaconf import DictConfig, OmegaConf
    from omegaconf.errors import OmegaConfBaseException

    from motionlm._config import config_error

    cls = APPS[app]
    kwargs: dict[str, Any] = {}
    keys = [k for k in (cfg.keys() if isinstance(cfg, DictConfig) else cfg) if k != "hydra"]
    check_known(keys, cls)
    for key in keys:
        if key == "paths":
            continue
        try:
            node = cfg._get_node(key) if isinstance(cfg, DictConfig) else None
            value = OmegaConf.to_object(node) if isinstance(node, DictConfig) or OmegaConf.is_list(node) else cfg[key]
        except OmegaConfBaseException as exc:
            raise config_error(exc) from None
        kwargs[key] = to_real(value, where=str(key))
    for key in ("model", "planner"):
        if key in kwargs and isinstance(kwargs[key], Mapping):
            raise ConfigError(f"{key}: expected a conf/{key}/ option (a typed configuration), got a plain mapping "
                              f"{dict(kwargs[key])!r}")
    return instantiate(cls, kwargs, where=app)


register()

__all__ = ["APPS", "GROUP_SCHEMAS", "register", "typed_config", "project_root", "Paths", "SweepApp", "TrainApp",
           "PlanApp", "CompareApp", "ReproduceApp", "PrepareApp", "ROOT_ENV"]
