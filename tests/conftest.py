"""Shared fixtures: the read-only ../shared folder beside the project, skipped with a reason where absent."""

from __future__ import annotations

from pathlib import Path

import pytest

import motionlm.pipeline.schema  # noqa: F401,E402  (Hydra's compose API needs the apps' structured configs)

PROJECT_ROOT = Path(__file__).resolve().parents[1]
SHARED = PROJECT_ROOT.parent / "shared"


def shared_path(*parts: str) -> Path:
    """A path under ../shared; the calling test is skipped with a clear reason if it is absent."""
    path = SHARED.joinpath(*parts)
    if not path.exists():
        pytest.skip(f"{path} is absent: tests that need the shared reference data run where ../shared sits beside the project")
    return path


@pytest.fixture(scope="session")
def shared_dir() -> Path:
    return shared_path()


@pytest.fixture(scope="session")
def real_data_dir() -> Path:
    return shared_path("data", "real")


@pytest.fixture(scope="session")
def srilm_ref_dir() -> Path:
    return shared_path("reference", "srilm")


@pytest.fixture(scope="session")
def kenlm_ref_dir() -> Path:
    return shared_path("reference", "kenlm")


def default_corpus(seed: int = 0):
    """``motionlm.prepare.default_corpus(seed)`` (corpus, catalogue) through the apps' corpus cache
    (``outputs/cache``, keyed by the generator's config and code; test_plan_startup.py checks that
    a cached corpus reads back as built): the tests that only use the default corpus share one
    generation per checkout instead of ~10 s each. tests/test_prepare.py runs the generator itself."""
    from motionlm.study.data import cached_corpus_and_catalogue

    return cached_corpus_and_catalogue({"source": "default", "seed": seed}, PROJECT_ROOT / "outputs" / "cache")


def compose_app(name: str, overrides=(), *, resolve: bool = True):
    """An app's config (conf/<name>.yaml) as Hydra composes it, with ``overrides``; resolved to
    plain containers unless ``resolve=False`` (then the DictConfig, hydra node removed)."""
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra
    from omegaconf import OmegaConf, open_dict

    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(PROJECT_ROOT / "conf"), version_base="1.3"):
        cfg = compose(config_name=name, overrides=list(overrides))
    if not resolve:
        return cfg
    with open_dict(cfg):
        cfg.paths.output_dir = "/tmp/motionlm-test-output"  # ${hydra:runtime.output_dir} exists only in a run
    return OmegaConf.to_container(cfg, resolve=True)
