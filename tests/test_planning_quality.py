"""Planning quality as a metric (motionlm.study.planning_quality): a seeded, validated suite."""

from __future__ import annotations

import pandas as pd
import pytest

from motionlm.errors import ConfigError
from motionlm.planning import validate
from motionlm.study.options import PlanningQualitySettings
from motionlm.study.planning_quality import PLANNING_COLUMNS, planning_quality, planning_suite


@pytest.fixture(scope="module")
def default():
    from conftest import default_corpus

    return default_corpus(0)


MODELS = {"3-gram wb": {"kind": "ngram", "order": 3, "smoothing": "wb"},
          "2-gram kn": {"kind": "ngram", "order": 2, "smoothing": "kn"}}


def test_the_suite_is_seeded_and_feasible(default):
    from motionlm.lm.factory import fit_scorer
    from motionlm.planning.translation import fit_translation

    corpus, cat = default
    lm = fit_scorer(MODELS["3-gram wb"], corpus.token_lists())
    tm = fit_translation(corpus, None, representatives=cat.representatives_)
    a = planning_suite(lm, tm, cat.representatives_, n_random=6, seed=1)
    b = planning_suite(lm, tm, cat.representatives_, n_random=6, seed=1)
    c = planning_suite(lm, tm, cat.representatives_, n_random=6, seed=2)
    assert a == b and a != c and len(a) == 9
    assert [t.name for t in a[:3]] == ["paper_task1", "paper_task2", "paper_task3"]
    for t in a[3:]:
        assert 4.0 <= t.distance_m <= 12.0
        for limb in ("LH", "RH"):
            assert len([w for w in t.windows if w.limb == limb]) <= 3


def test_planning_quality_is_deterministic_and_every_plan_is_valid(default, tmp_path):
    corpus, cat = default
    st = PlanningQualitySettings(n_random=3, seed=0)
    t1, plans = planning_quality(corpus, cat, MODELS, tmp_path / "a", settings=st)
    t2, _ = planning_quality(corpus, cat, MODELS, tmp_path / "b", settings=st)
    pd.testing.assert_frame_equal(t1, t2)
    assert list(pd.read_csv(tmp_path / "a" / "planning_quality.csv").columns) == PLANNING_COLUMNS
    assert list(t1["model"]) == list(MODELS) and (t1["tasks"] == 6).all()
    assert set(plans["status"]) <= {"ok", "failed"}  # "invalid" would mean a plan broke a constraint
    assert (t1["success_rate"] > 0.5).all()
    ok = plans[plans["status"] == "ok"]
    assert (ok["overshoot_m"] >= -1e-6).all() and (ok["judge_log10_prob"] < 0).all()
    assert "held-out" in t1.attrs["judge"]
    # the plans written are the ones validate accepts: re-plan one and check it independently
    from motionlm.lm.factory import fit_scorer
    from motionlm.planning import plan
    from motionlm.planning.translation import fit_translation
    from motionlm.planning.task import paper_task

    train = [corpus.token_lists()[i] for i in corpus.folds(5)[0].train]
    lm = fit_scorer(MODELS["3-gram wb"], train)
    tm = fit_translation(corpus, None, representatives=cat.representatives_)
    task = paper_task(1, representatives=cat.representatives_)
    p = plan(task, lm, tm, strategy="astar")
    assert validate(p, task, translation=tm, scorer=lm) == []
    assert " ".join(p.tokens) == ok[(ok["model"] == "3-gram wb") & (ok["task"] == "paper_task1")]["tokens"].iloc[0]


def test_settings_are_checked():
    with pytest.raises(ConfigError, match="judge"):
        PlanningQualitySettings(judge="oracle")
    with pytest.raises(ConfigError, match="n_random"):
        PlanningQualitySettings(n_random=-1)


def test_compare_planning_true_writes_planning_quality_beside_perplexity(default, tmp_path):
    from motionlm.pipeline.jobs import compare_runs
    from motionlm.study.data import CorpusSpec
    from motionlm.study.jobs import CVSettings, run_sweep

    corpus, _ = default
    run_sweep(corpus, [{"kind": "ngram", "order": o, "smoothing": "wb"} for o in (2, 3)], root_dir=tmp_path / "sweep",
              cv=CVSettings(n_folds=5), corpus_spec=CorpusSpec().to_dict(), tensorboard=False)
    out = compare_runs({"runs": [str(tmp_path / "sweep")], "planning": True, "figure": False,
                        "planning_suite": {"n_random": 1, "workers": 1}}, tmp_path / "cmp")
    table = pd.read_csv(tmp_path / "cmp" / "planning_quality.csv")
    assert list(table.columns) == PLANNING_COLUMNS
    assert len(table) == 1 and table["tasks"].iloc[0] == 4  # the best n-gram of the comparison, 3 + 1 tasks
    md = (tmp_path / "cmp" / "planning_quality.md").read_text()
    assert "pooled_ppl" in md and "held-out" in md
    assert out.significance is not None and (tmp_path / "cmp" / "significance.csv").exists()
