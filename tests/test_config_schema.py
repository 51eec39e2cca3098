"""One typed configuration: every app's config is a Hydra structured config built from the
library's dataclasses (motionlm.pipeline.schema). The defaults of code and conf/ are one; a wrongly
typed value, an unknown key and an out-of-range value are refused, with Hydra's message at compose
time or the dataclass's own message before any work, and a non-zero exit."""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from omegaconf import OmegaConf

from conftest import PROJECT_ROOT, compose_app
from motionlm._config import to_plain
from motionlm.errors import ConfigError
from motionlm.lm.config import MixtureConfig, NgramConfig
from motionlm.lm.neural.config import LSTMConfig, TransformerConfig
from motionlm.paper import PAPER_TASKS
from motionlm.pipeline.schema import APPS, typed_config
from motionlm.planning.options import AStarOptions, BeamOptions, BestFirstOptions
from motionlm.planning.task import Task
from motionlm.prepare import SyntheticData

CONF = PROJECT_ROOT / "conf"
APP_NAMES = sorted(APPS)


def _typed(app: str, overrides=()):
    return typed_config(compose_app(app, overrides, resolve=False), app)


# ---- the defaults of code and conf/ are one ----------------------------------------------------

#: what each app's conf/<app>.yaml composes in besides its schema's defaults: the group defaults
#: (the model, planner, task, data of its defaults list) and the one value an app file sets
EXPECTED = {
    "sweep": {"model": NgramConfig()},
    "train": {"model": LSTMConfig()},
    "plan": {"model": NgramConfig(), "planner": AStarOptions(), "task": Task.from_config(PAPER_TASKS[1])},
    "walk": {"model": NgramConfig(), "planner": AStarOptions(), "task": Task.from_config(PAPER_TASKS[1])},
    "compare": {},
    "reproduce": {"models": {"ngram": NgramConfig(), "lstm": LSTMConfig(), "transformer": TransformerConfig()},
                  "planner": AStarOptions()},
    "sample": {"model": NgramConfig()},
    "prepare": {"data": SyntheticData()},  # gait_references: the real walks of ../shared, set in conf/prepare.yaml
}


@pytest.mark.parametrize("app", APP_NAMES)
def test_each_app_composed_with_no_overrides_is_its_schema_at_its_defaults(app):
    typed = _typed(app)
    cls = APPS[app]
    required = {f.name: EXPECTED[app][f.name] for f in dataclasses.fields(cls)
                if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING}
    expected = dataclasses.replace(cls(**required), **{k: v for k, v in EXPECTED[app].items() if k not in required})
    got, want = to_plain(typed), to_plain(expected)
    if app == "prepare":
        assert [r["name"] for r in got.pop("gait_references")] == ["KIT 395", "OpenSim walk"]
        want.pop("gait_references")
    got.pop("paths"), want.pop("paths")
    assert got == want


def test_mixture_defaults_are_the_schema_with_the_table2_best_ngram():
    typed = _typed("plan", ["model=mixture"])
    assert typed.model == MixtureConfig(components={"ngram": NgramConfig(order=4), "lstm": LSTMConfig()})


@pytest.mark.parametrize("group, option, cls", [
    ("planner", "astar", AStarOptions), ("planner", "beam", BeamOptions), ("planner", "best_first", BestFirstOptions),
    ("model", "ngram", NgramConfig), ("model", "lstm", LSTMConfig), ("model", "transformer", TransformerConfig)])
def test_group_options_hold_no_values_of_their_own(group, option, cls):
    raw = OmegaConf.to_container(OmegaConf.load(CONF / group / f"{option}.yaml"))
    assert set(raw) == {"defaults"}, f"conf/{group}/{option}.yaml restates values: {sorted(set(raw) - {'defaults'})}"
    assert typed_config(compose_app("plan", [f"{group}={option}"], resolve=False), "plan").__getattribute__(group) == cls()


def test_yaml_files_state_only_what_differs_from_the_schema():
    # every leaf a group file or app file sets differs from the default it overrides
    seg = OmegaConf.load(CONF / "segmentation" / "default.yaml")
    assert seg is None or not OmegaConf.to_container(seg), "conf/segmentation/default.yaml restates the defaults"
    assert set(OmegaConf.to_container(OmegaConf.load(CONF / "data" / "synthetic.yaml"))) == {"defaults"}
    mixture = OmegaConf.to_container(OmegaConf.load(CONF / "model" / "mixture.yaml"))
    assert mixture["components"] == {"ngram": {"order": 4}} and NgramConfig().order != 4
    for app in APP_NAMES:
        raw = OmegaConf.to_container(OmegaConf.load(CONF / f"{app}.yaml"))
        own = set(raw) - {"defaults", "hydra"}
        assert own <= {"gait_references"}, f"conf/{app}.yaml sets {sorted(own)}: defaults belong in its schema"


def test_the_paper_tasks_come_from_one_module():
    assert not list((CONF / "task").glob("paper_task*.yaml"))  # stored from motionlm.paper.PAPER_TASKS
    for k, task in PAPER_TASKS.items():
        # the schema adds the options the paper does not have at their defaults (max_slip_m: null)
        assert compose_app("plan", [f"task=paper_task{k}"])["task"] == {"max_slip_m": None, **task}


def test_corpus_and_cv_have_one_shape_in_every_app():
    for app in ("sweep", "train", "plan", "reproduce", "sample"):
        cfg = compose_app(app)
        assert set(cfg["corpus"]) == {"source", "path", "seed", "n_motions"}, app
        if app not in ("plan", "sample"):
            assert set(cfg["cv"]) == {"n_folds", "fold_seed"}, app


# ---- refusals --------------------------------------------------------------------------------------

WRONG_TYPE = {"sweep": "model.order=3.5", "train": "model.dropout=high", "plan": "planner.cell_m=wide",
              "compare": "paper=maybe", "reproduce": "cv.n_folds=five", "prepare": "data.trials_per_task=true",
              "sample": "n=many", "walk": "replan_every_pose=often"}
UNKNOWN_KEY = {"sweep": "+model.bogus=1", "train": "+model.hidden=64", "plan": "+task.bogus=1",
               "compare": "+bogus=1", "reproduce": "+table2.order=3", "prepare": "+segmentation.support.min_s=1",
               "sample": "+temp=1", "walk": "+events.0.bogus=1"}
OUT_OF_RANGE = {"sweep": "model.order=0", "train": "cv.n_folds=1", "plan": "task.distance_m=-3",
                "compare": "value=median", "reproduce": "stages=[table9]", "prepare": "data.noise_std_m=0.5",
                "sample": "temperature=0", "walk": "events.0.early_m=-0.5"}


@pytest.mark.parametrize("app", APP_NAMES)
def test_every_app_refuses_a_wrong_type_at_compose_time(app):
    from hydra.errors import ConfigCompositionException

    with pytest.raises(ConfigCompositionException, match="Error merging override"):
        compose_app(app, [WRONG_TYPE[app]], resolve=False)


@pytest.mark.parametrize("app", APP_NAMES)
@pytest.mark.parametrize("table", ["unknown", "range"])
def test_every_app_refuses_an_unknown_key_and_an_out_of_range_value_before_any_work(app, table):
    override = (UNKNOWN_KEY if table == "unknown" else OUT_OF_RANGE)[app]
    key = override.lstrip("+").split("=")[0]
    with pytest.raises(ConfigError) as exc:
        _typed(app, [override])
    message = str(exc.value)
    if table == "unknown":
        assert f"Key '{key.split('.')[-1]}' not in" in message
    assert key.split(".")[-1] in message or key.split(".")[0] in message


@pytest.mark.parametrize("value, expected", [("no", False), ("yes", True), ("false", False), ("on", True)])
def test_booleans_take_what_omegaconf_takes(value, expected):
    assert _typed("sweep", [f"model.interpolate={value}"]).model.interpolate is expected


def test_an_integer_other_than_0_or_1_for_a_boolean_is_refused_on_the_command_line(tmp_path):
    from motionlm.pipeline.jobs import check_bool_overrides

    cfg = compose_app("sweep", ["model.unk=2", "full_model=1"], resolve=False)
    assert cfg.model.unk is True  # what OmegaConf makes of it
    with pytest.raises(ConfigError, match=r"model.unk=2: expected a boolean"):
        check_bool_overrides(cfg, ["model.unk=2", "full_model=1"])
    with pytest.raises(ConfigError, match=r"full_model=-3: expected a boolean"):
        check_bool_overrides(cfg, ["full_model=-3"])
    check_bool_overrides(cfg, ["full_model=1", "model.interpolate=0", "model.order=2", "seed=7", "+model.x=2"])
    done = _app("sweep.py", "model.interpolate=2", f"hydra.run.dir={tmp_path}")  # the app runs the check
    assert done.returncode == 1 and done.stderr.strip().splitlines()[-1] == (
        "configuration error: model.interpolate=2: expected a boolean (true/false, yes/no, on/off or 0/1), got an integer")


def test_booleans_refuse_anything_else():
    from hydra.errors import ConfigCompositionException

    with pytest.raises(ConfigCompositionException):
        compose_app("sweep", ["model.interpolate=maybe"], resolve=False)


def _app(script: str, *args: str, cwd: Path | None = None, timeout: int = 300) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in ("HYDRA_FULL_ERROR", "PROJECT_ROOT")}
    return subprocess.run([sys.executable, str(PROJECT_ROOT / "experiments" / script), *args], cwd=cwd or PROJECT_ROOT,
                          env=env, capture_output=True, text=True, timeout=timeout)


@pytest.mark.parametrize("app", ["sweep", "plan", "prepare"])
def test_apps_exit_non_zero_with_hydras_message_or_one_line(app, tmp_path):
    wrong = _app(f"{app}.py", WRONG_TYPE[app], f"hydra.run.dir={tmp_path / 'a'}")
    assert wrong.returncode != 0 and "Error merging override" in wrong.stderr
    for name, override in (("b", OUT_OF_RANGE[app]), ("c", UNKNOWN_KEY[app])):
        bad = _app(f"{app}.py", override, f"hydra.run.dir={tmp_path / name}")
        assert bad.returncode == 1
        assert bad.stderr.strip().splitlines()[-1].startswith("configuration error: ")
        assert not (tmp_path / name / "metrics.json").exists()  # refused before any work


@pytest.mark.slow
@pytest.mark.parametrize("app", sorted(set(APP_NAMES) - {"sweep", "plan", "prepare"}))
def test_the_other_apps_exit_non_zero_on_each_kind_of_bad_value(app, tmp_path):
    for i, override in enumerate((WRONG_TYPE[app], UNKNOWN_KEY[app], OUT_OF_RANGE[app])):
        done = _app(f"{app}.py", override, f"hydra.run.dir={tmp_path / str(i)}")
        assert done.returncode != 0, (override, done.stdout[-500:])
        assert ("Error merging override" in done.stderr or "configuration error: " in done.stderr), done.stderr[-800:]


def test_a_bad_value_in_a_multirun_is_a_recorded_failure_and_a_non_zero_exit(tmp_path):
    corpus = tmp_path / "c.txt"
    corpus.write_text("a b c\nb c a\nc a b\na c b\n")
    done = _app("sweep.py", "-m", "model.order=0,2", "model.smoothing=wb", "cv.n_folds=2", "corpus.source=srilm_text",
                f"corpus.path={corpus}", f"hydra.sweep.dir={tmp_path / 'sw'}")
    assert done.returncode == 1, done.stderr[-1500:]
    bad = json.loads((tmp_path / "sw" / "corpus.source=srilm_text,cv.n_folds=2,model.order=0,model.smoothing=wb" / "metrics.json").read_text())
    assert bad["status"] == "failed" and bad["failure"] == "error" and "order=0" in bad["error"]
    good = json.loads((tmp_path / "sw" / "corpus.source=srilm_text,cv.n_folds=2,model.order=2,model.smoothing=wb" / "metrics.json").read_text())
    assert good["status"] == "ok"
    assert "FAILED" in done.stderr and "not SRILM's refusal" in done.stderr


# ---- values that would run another experiment than the one asked for (the cfg-fuzz sweep) ---------

#: (app, overrides, a piece of the message): each is accepted by the types but is silently ignored
#: or replaced where it is not refused
IGNORED_OR_WRONG = [
    ("sweep", ["corpus.path=corpus.txt"], "corpus.path=corpus.txt: corpus.source=default generates"),
    ("plan", ["corpus.n_motions=30"], "corpus.n_motions=30: only corpus.source=synthetic"),
    ("sample", ["corpus.source=srilm_text", "corpus.path=c.txt", "corpus.seed=3"], "corpus.seed=3"),
    ("train", ["corpus.source=synthetic", "corpus.n_motions=20", "corpus.path=c.txt"], "corpus.path=c.txt"),
    ("walk", ["events.0.extra_m=2"], "extra_m is not read by a window_ends event"),
    ("walk", ["events=[{at_m: 1.0, kind: walk_extended, extra_m: 1.0, limb: LH}]"], "limb is not read"),
    ("walk", ["events=[{at_m: 30.0, kind: window_ends, limb: RH, early_m: 0.5}]"], "is never seen: the walk ends at 6 m"),
    ("reproduce", ["stages=[]"], "give at least one stage"),
    ("reproduce", ["+models.bogus.kind=ngram"], "unknown model(s) ['bogus']"),
    ("reproduce", ["model@models.lstm=transformer"], "models.lstm: expected the lstm configuration"),
    ("reproduce", ["sampling.temperature=inf"], "temperature a finite number"),
    ("compare", ["planning_suite.seed=-1"], "planning.seed must be >= 0"),
    ("prepare", ["segmentation.contacts.hands.enter_distance_m=-inf"], "a negative distance would never enter"),
    ("prepare", ["segmentation.catalogue.random_state=-1"], "random_state must be null or an integer seed >= 0"),
]


@pytest.mark.parametrize("app, overrides, message", IGNORED_OR_WRONG, ids=[" ".join(c[1])[:40] for c in IGNORED_OR_WRONG])
def test_a_value_that_would_be_ignored_is_refused_before_any_work(app, overrides, message):
    with pytest.raises(ConfigError) as exc:
        _typed(app, overrides)
    assert message in str(exc.value) and len(str(exc.value).splitlines()) == 1


def test_a_walk_event_after_an_extension_of_the_walk_is_seen():
    typed = _typed("walk", ["events=[{at_m: 2.0, kind: walk_extended, extra_m: 2.0}, "
                            "{at_m: 7.0, kind: window_ends, limb: RH, early_m: 0.5}]"])
    assert [e.at_m for e in typed.events] == [2.0, 7.0]


def test_the_inputs_a_config_names_are_checked_before_any_work(tmp_path):
    from motionlm.pipeline.jobs import check_inputs

    (tmp_path / "empty").mkdir()
    arpa = tmp_path / "lm.arpa"
    arpa.write_text("\\data\\\n")
    cases = [
        ("plan", [f"model.arpa={tmp_path / 'missing.arpa'}"], "model.arpa="),
        ("plan", ["model.arpa=''"], "model.arpa='': no such file"),
        ("sample", [f"model.from_run={tmp_path / 'empty'}"], "no saved model there"),
        ("plan", ["model=lstm", f"model.checkpoint={tmp_path / 'missing.pt'}"], "model.checkpoint="),
        ("plan", ["model=mixture", f"+model.components.a.from_run={tmp_path / 'nope'}"], "no such directory"),
        ("sweep", [f"model.arpa={arpa}"], "cross-validation fits the model on each fold"),
        ("train", ["corpus.source=srilm_text", f"corpus.path={tmp_path / 'missing.txt'}"], "no such file"),
        ("plan", ["corpus.source=prepare", f"corpus.path={tmp_path / 'empty'}"], "no corpus.json there"),
        ("prepare", ["data=folder", f"data.path={tmp_path / 'missing'}"], "no such folder"),
    ]
    for app, overrides, message in cases:
        with pytest.raises(ConfigError, match=message.replace("(", r"\(")):
            check_inputs(_typed(app, overrides), app)
    check_inputs(_typed("plan", [f"model.arpa={arpa}"]), "plan")  # there: read (and checked) by the run
