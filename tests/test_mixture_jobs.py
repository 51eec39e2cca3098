"""``model=mixture`` in the apps: the factory fits a mixture of any components (EM weights on
held-out training text), the sweep job records the fitted weights per fold, the comparison labels
it, and a component can come from a finished run's recorded configuration."""

from __future__ import annotations

import json

import pytest
from hydra import compose, initialize_config_dir

from conftest import shared_path
from motionlm.corpus import PoseCorpus
from motionlm.errors import ConfigError
from motionlm.lm.factory import check_model_config, fit_scorer, mixture_components
from motionlm.lm.mixture import MixtureScorer
from motionlm.lm.ngram import estimate
from motionlm.lm.scoring import perplexity
from motionlm.study.compare import scan_runs
from motionlm.study.jobs import CVSettings, run_cv_job
from test_configs import CONF

NGRAM_A = {"kind": "ngram", "order": 3, "smoothing": "wb"}
NGRAM_B = {"kind": "ngram", "order": 2, "smoothing": "gt"}


@pytest.fixture(scope="module")
def corpus() -> PoseCorpus:
    return PoseCorpus.from_srilm_text(shared_path("reference", "srilm", "corpora", "shapepose.txt")).subset(range(60))


def test_conf_model_mixture_composes_an_ngram_and_an_lstm_that_check():
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        cfg = compose(config_name="sweep", overrides=["model=mixture", "model.components.ngram.order=3"])
    model = dict(cfg.model)
    assert model["kind"] == "mixture" and list(model["components"]) == ["ngram", "lstm"]
    assert model["components"]["ngram"]["order"] == 3 and model["components"]["ngram"]["smoothing"] == "wb"
    assert model["components"]["lstm"]["kind"] == "lstm"
    check_model_config(model)


def test_em_mixture_fits_weights_on_held_out_training_text_and_beats_a_worse_component(corpus):
    sents = corpus.token_lists()
    train, test = sents[:48], sents[48:]
    mix = fit_scorer({"kind": "mixture", "components": {"a": NGRAM_A, "b": NGRAM_B}, "weights": "em",
                      "heldout_every": 4}, train)
    assert isinstance(mix, MixtureScorer)
    w = mix.fit_summary["mixture_weights"]
    assert set(w) == {"a", "b"} and abs(sum(w.values()) - 1) < 1e-9 and mix.fit_summary["em_iterations"] >= 1
    # the components are refitted on all of train: the same models as fitted directly
    a = estimate(train, order=3, smoothing="wb")
    assert perplexity(mix.components[0], test).logprob == perplexity(a, test).logprob
    worst = max(perplexity(c, test).ppl for c in mix.components)
    assert perplexity(mix, test).ppl < worst


def test_fixed_weights_as_a_mapping_or_a_list(corpus):
    sents = corpus.token_lists()
    by_name = fit_scorer({"kind": "mixture", "components": {"a": NGRAM_A, "b": NGRAM_B}, "weights": {"b": 0.25, "a": 0.75}}, sents)
    by_list = fit_scorer({"kind": "mixture", "components": {"a": NGRAM_A, "b": NGRAM_B}, "weights": [0.75, 0.25]}, sents)
    assert by_name.weights == by_list.weights == (0.75, 0.25)
    assert perplexity(by_name, sents).logprob == perplexity(by_list, sents).logprob


@pytest.mark.parametrize("cfg,match", [
    ({"kind": "mixture", "components": {}}, "give the mixture's components"),
    ({"kind": "mixture", "components": {"a": NGRAM_A}, "wieghts": "em"}, "model.wieghts: Key 'wieghts' not in 'MixtureConfig'"),
    ({"kind": "mixture", "components": {"a": NGRAM_A, "b": NGRAM_B}, "weights": [0.5, 0.6]}, "sum"),
    ({"kind": "mixture", "components": {"a": NGRAM_A, "b": NGRAM_B}, "weights": {"a": 1.0}}, "missing \\['b'\\]"),
    ({"kind": "mixture", "components": {"a": NGRAM_A, "b": NGRAM_B}, "weights": "maybe"}, "expected 'em'"),
    ({"kind": "mixture", "components": {"a": {"kind": "mixture", "components": {}}}}, "cannot be a component"),
    ({"kind": "mixture", "components": {"a": {"from_run": "/nonexistent/run"}}}, "no model configuration found"),
])
def test_bad_mixture_configurations_fail_before_any_fold(cfg, match):
    with pytest.raises(ConfigError, match=match):
        check_model_config(cfg)


def test_a_component_from_a_finished_run_takes_its_recorded_model_config(tmp_path, corpus):
    run = tmp_path / "run"
    run_cv_job(corpus, NGRAM_A, run_dir=run, cv=CVSettings(n_folds=3), tensorboard=False)
    comps = mixture_components({"kind": "mixture", "components": {"old": {"from_run": str(run), "order": 2}}})
    assert comps[0][1]["kind"] == "ngram" and comps[0][1]["smoothing"] == "wb" and comps[0][1]["order"] == 2


def test_a_mixture_cv_job_records_the_weights_of_every_fold_and_compares_by_its_components(tmp_path, corpus):
    cfg = {"kind": "mixture", "components": {"ngram": NGRAM_A, "bigram": NGRAM_B}, "weights": "em"}
    out = run_cv_job(corpus, cfg, run_dir=tmp_path / "mix", cv=CVSettings(n_folds=3), tensorboard=False)
    m = json.loads((tmp_path / "mix" / "metrics.json").read_text())
    assert m["status"] == "ok" and out.pooled_ppl == out.pooled_ppl
    for fold in m["folds"]:
        assert set(fold["mixture_weights"]) == {"ngram", "bigram"}
    df = scan_runs([tmp_path])
    assert df["label"].tolist() == ["mixture (3-gram wb + 2-gram gt)"] or \
        sorted(df["label"].iloc[0][9:-1].split(" + ")) == ["2-gram gt", "3-gram wb"]
