"""Every primary config in conf/ and every experiment preset composes with Hydra's compose API."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from hydra import compose, initialize_config_dir
from hydra.core.global_hydra import GlobalHydra
from hydra.core.hydra_config import HydraConfig
from hydra.utils import get_class
from omegaconf import OmegaConf, open_dict, read_write

# conf/hydra/launcher/{joblib,submitit_*}.yaml share their names with the launcher plugins' structured
# configs, so Hydra validates them against those schemas and says that this "automatic schema
# matching" is deprecated; the presets are complete configs and compose the same either way.
pytestmark = pytest.mark.filterwarnings("ignore:(?s).*validated against ConfigStore schema with the same name:UserWarning")

CONF = Path(__file__).resolve().parents[1] / "conf"
PRIMARY = sorted(p.stem for p in CONF.glob("*.yaml"))
PRESETS = sorted(p.stem for p in (CONF / "experiment").glob("*.yaml"))
#: the app each of this area's presets is written for (other presets: any primary that composes)
PRESET_APPS = {"table2": "sweep", "neural_vs_ngram": "reproduce", "learning_curve": "reproduce"}
LAUNCHERS = sorted(p.stem for p in (CONF / "hydra" / "launcher").glob("*.yaml"))


def _compose(name: str, overrides=()):
    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        cfg = compose(config_name=name, overrides=list(overrides), return_hydra_config=True)
    HydraConfig.instance().set_config(cfg)  # so ${hydra:...} interpolations resolve, as in an app
    return cfg


def _resolved(cfg):
    with read_write(cfg.hydra), open_dict(cfg.hydra):
        cfg.hydra.runtime.output_dir = "/tmp/motionlm-test-configs"
        cfg.hydra.runtime.cwd = str(CONF.parent)
    HydraConfig.instance().set_config(cfg)
    job = cfg.copy()
    with open_dict(job):
        del job["hydra"]
    return OmegaConf.to_container(job, resolve=True)


def _uses_experiment(name: str) -> bool:
    defaults = (yaml.safe_load((CONF / f"{name}.yaml").read_text()) or {}).get("defaults", [])
    return any(isinstance(d, dict) and "experiment" in d for d in defaults)


def test_the_study_primary_configs_exist():
    assert {"sweep", "compare", "reproduce"} <= set(PRIMARY)
    assert {"table2", "neural_vs_ngram", "learning_curve"} <= set(PRESETS)
    assert {"joblib", "submitit_local", "submitit_slurm"} <= set(LAUNCHERS)


@pytest.mark.parametrize("name", PRIMARY)
def test_every_primary_config_composes_and_resolves(name):
    cfg = _resolved(_compose(name))
    assert cfg.get("seed") == 0, f"conf/{name}.yaml: every app takes its seed from the config (seed: 0)"


@pytest.mark.parametrize("preset", PRESETS)
def test_every_experiment_preset_composes(preset):
    text = (CONF / "experiment" / f"{preset}.yaml").read_text()
    assert text.lstrip().startswith("# @package _global_"), f"conf/experiment/{preset}.yaml: deltas need _global_"
    apps = [PRESET_APPS[preset]] if preset in PRESET_APPS else [p for p in PRIMARY if _uses_experiment(p)]
    composed = []
    for app in apps:
        try:
            composed.append(_resolved(_compose(app, [f"experiment={preset}"])))
        except Exception as exc:  # noqa: BLE001 - reported below if no app accepts the preset
            if preset in PRESET_APPS:
                raise
            last = exc
    assert composed, f"experiment={preset} composes with none of {apps}: {last}"


def test_table2_preset_sweeps_the_papers_grid():
    cfg = _compose("sweep", ["experiment=table2"])
    params = cfg.hydra.sweeper.params
    assert params["model.order"] == "2,3,4,5,6" and params["model.smoothing"] == "gt,kn,wb"
    assert cfg.sweep_name == "table2" and cfg.cv.n_folds == 5 and cfg.model.kind == "ngram"


def test_sweep_job_dirs_are_named_by_their_overrides():
    cfg = _compose("sweep", ["model.order=4", "model.smoothing=kn", "sweep_name=x", "hydra/launcher=joblib"])
    assert cfg.hydra.sweep.dir == str(CONF.parent / "outputs" / "sweep" / "x")  # under the project root, from any cwd
    assert OmegaConf.to_container(cfg.hydra.sweep)["subdir"] == "${hydra.job.override_dirname}"
    assert "sweep_name" in cfg.hydra.job.config.override_dirname.exclude_keys


@pytest.mark.parametrize("launcher", LAUNCHERS)
def test_launcher_presets_name_an_importable_launcher(launcher):
    cfg = _compose("sweep", [f"hydra/launcher={launcher}"])
    cls = get_class(cfg.hydra.launcher._target_)
    assert cls.__name__.endswith("Launcher")


def test_reproduce_budget_reduces_the_curve_not_the_training():
    cfg = _resolved(_compose("reproduce"))
    # every model trains at its own sizes and epochs (early stopping): no caps anywhere
    overrides = cfg["neural"]["overrides"]
    for name in ("lstm", "transformer"):
        assert "epochs" not in overrides and "patience" not in overrides
    lc = cfg["learning_curve"]
    assert lc["neural_overrides"] == {}
    assert lc["sizes"] == [140, 280] and lc["seeds"] >= 2 and lc["catalogue"] == "largest"
    assert cfg["neural"]["seeds"] == 3 and cfg["models"]["ngram"]["kind"] == "ngram"
    full = _resolved(_compose("reproduce", ["experiment=learning_curve"]))["learning_curve"]
    assert full["sizes"] == [140, 700, 1400, 7000] and full["seeds"] == 3 and full["neural_overrides"] == {}


def test_misspelt_override_fails_at_compose_time():
    from hydra.errors import ConfigCompositionException

    with pytest.raises(ConfigCompositionException):
        _compose("sweep", ["experiment=no_such_preset"])
