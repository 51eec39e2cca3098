"""The main job's library function on a miniature: stages, report sections, reruns reproduce."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from motionlm.corpus import PoseCorpus
from motionlm.errors import ConfigError
from motionlm.pipeline.reproduce import Progress, run_reproduce

from test_experiments_fakes import fake_fit
from conftest import shared_path

MINI = {
    "seed": 0,
    "stages": ["table2", "neural", "learning_curve"],
    "corpus": {"source": "srilm_text", "path": "unused", "seed": 0, "n_motions": None},
    "cv": {"n_folds": 3, "fold_seed": None},
    "tensorboard": False,
    "models": {"ngram": {"kind": "ngram", "order": 3, "smoothing": "wb", "interpolate": False, "cutoffs": "default"},
               "lstm": {"kind": "lstm", "epochs": 50}},
    "table2": {"orders": [2, 3, 4], "smoothing": ["gt", "kn", "wb"], "value": "pooled_ppl"},
    "neural": {"overrides": {"epochs": 2}},
    "learning_curve": {"sizes": [30, 60], "n_folds": {30: 2, 60: 3}, "neural_overrides": {60: {"lstm": {"epochs": 1}}}},
}


@pytest.fixture(scope="module")
def corpus() -> PoseCorpus:
    return PoseCorpus.from_srilm_text(shared_path("reference", "srilm", "corpora", "shapepose.txt")).subset(range(60))


def _run(corpus, tmp_path, cfg=MINI, name="run"):
    lines = []
    seen_cfgs = []

    def fit(model_cfg, train, **kw):
        seen_cfgs.append(dict(model_cfg))
        return fake_fit(model_cfg, train, **kw)

    res = run_reproduce(cfg, tmp_path / name, fit=fit, corpus=corpus,
                        corpus_for_size=lambda n: corpus.subset(range(n)), progress=Progress(lines.append))
    return res, lines, seen_cfgs


def test_miniature_reproduce_writes_every_requested_section(corpus, tmp_path):
    res, lines, seen = _run(corpus, tmp_path)
    text = res.report_path.read_text()
    assert "## Table II" in text and "(paper 3.7684)" in text
    assert "| 4 | " in text and "failed" in text  # the fake's KN failure is shown as failed
    assert "## Neural vs n-gram" in text and "| lstm |" in text
    assert "## Learning curve" in text and "learning_curve/learning_curve.png" in text
    assert (res.run_dir / "compare" / "table2_heatmap.png").exists()
    assert (res.run_dir / "learning_curve" / "learning_curve.png").exists()
    m = json.loads((res.run_dir / "metrics.json").read_text())
    assert m["table2"]["best"] == "4-gram gt" and m["table2"]["n_failed"] == 1
    assert set(m["learning_curve"]) == {"30/4-gram gt", "30/lstm", "60/4-gram gt", "60/lstm"}
    # neural overrides reach the model configuration, the per-size caps only at their size
    lstm_epochs = [c["epochs"] for c in seen if c["kind"] == "lstm"]
    assert set(lstm_epochs) == {2, 1}
    assert any(line.startswith("[00:") and "Table II" in line for line in lines)  # progress with elapsed time


def test_rerunning_reproduce_gives_the_same_numbers(corpus, tmp_path):
    a, _, _ = _run(corpus, tmp_path, name="a")
    b, _, _ = _run(corpus, tmp_path, name="b")
    ma, mb = (json.loads((r.run_dir / "metrics.json").read_text()) for r in (a, b))
    for key in ("table2", "neural_vs_ngram", "learning_curve", "corpus"):
        assert ma[key] == mb[key]


def test_unknown_stage_is_rejected_with_the_known_ones(corpus, tmp_path):
    with pytest.raises(ConfigError, match=r"unknown stage\(s\) \['tabel2'\]; known: \['table1'"):
        run_reproduce({**MINI, "stages": ["tabel2"]}, tmp_path, fit=fake_fit, corpus=corpus, progress=lambda s: None)


# ---- the app itself, with the real engines ---------------------------------------------------

def _engines_missing() -> list[str]:
    import importlib

    missing = []
    for mod, attr in (("motionlm.prepare", "default_corpus"), ("motionlm.lm.ngram", "estimate"),
                      ("motionlm.lm.neural", "fit_from_config"), ("motionlm.planning.search", "plan")):
        try:
            if not hasattr(importlib.import_module(mod), attr):
                missing.append(f"{mod}.{attr}")
        except ImportError:
            missing.append(mod)
    return missing


def _reproduce_app(tmp_path, *overrides, timeout=600):
    import os
    import subprocess
    import sys

    from conftest import PROJECT_ROOT

    missing = _engines_missing()
    if missing:
        pytest.skip(f"reproduce needs {missing}")
    proc = subprocess.run([sys.executable, "experiments/reproduce.py", f"hydra.run.dir={tmp_path}", *overrides],
                          cwd=PROJECT_ROOT, env={**os.environ, "HYDRA_FULL_ERROR": "1"}, capture_output=True,
                          text=True, timeout=timeout)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return proc


MINIATURE = ["table2.orders=[2,3]", "table2.smoothing=[wb,kn]", "cv.n_folds=2", "plans.tasks=[1]",
             "+neural.overrides.epochs=1", "neural.seeds=2", "learning_curve.sizes=[70,140]", "learning_curve.n_folds=2",
             "learning_curve.neural_overrides={}", "learning_curve.seeds=1", "sampling.n=100", "sampling.max_length=60",
             "planning.n_random=1"]


def check_miniature_report(tmp_path, proc) -> None:
    """What a run of the app with MINIATURE writes (test_experiments_reproduce_repeat.py runs it: one
    app run serves both tests)."""
    assert "[00:" in proc.stdout  # progress with elapsed time
    text = (tmp_path / "report.md").read_text()
    for section in ("## Table I", "## Table II", "### Table III: plan of task 1", "## Neural vs n-gram",
                    "### Are the differences significant?", "## Sampling", "## Planning quality", "## Learning curve"):
        assert section in text, section
    assert "(2 seeds)" in text  # neural models: mean ± sd over seeds
    sig = pd.read_csv(tmp_path / "compare" / "significance.csv")
    assert list(sig.columns) == ["model_a", "model_b", "delta_log10_prob_per_token", "ci_low", "ci_high", "p_value",
                                 "n_sentences"] and len(sig) >= 6
    samp = pd.read_csv(tmp_path / "sampling" / "sampling.csv")
    best = json.loads((tmp_path / "metrics.json").read_text())["table2"]["best"]
    assert list(samp["model"]) == [best, "lstm", "transformer", "mixture"]
    pq = pd.read_csv(tmp_path / "planning" / "planning_quality.csv")
    assert len(pq) == 4 and (pq["tasks"] == 4).all()
    assert "| 2Feet | LF-RF |" in text and "(paper 662)" not in text  # paper values sit in their own column
    for fig in ("compare/table2_heatmap.png", "plans/task1/plan.png", "plans/task1/contacts.png",
                "sampling/sampling.png", "learning_curve/learning_curve.png"):
        assert f"]({fig})" in text and (tmp_path / fig).exists()
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert m["plans"]["task1"]["status"] == "ok" and m["plans"]["task1"]["distance_m"] >= 6.0 - 1e-6
    assert set(m["neural_vs_ngram"]) >= {"lstm", "transformer"}
    assert (tmp_path / "config.yaml").exists() and m["provenance"]["seed"] == 0
    # the plans are the plan app's own runs, and the best model is saved for plan.py model.from_run
    plan_m = json.loads((tmp_path / "plans" / "task1" / "metrics.json").read_text())
    assert plan_m["kind"] == "plan" and plan_m["status"] == "ok" and plan_m["model"]["kind"] == "ngram"
    from motionlm.pipeline.jobs import plan_inputs

    scorer, _, _, used = plan_inputs({"seed": 0, "model": {"kind": "ngram", "from_run": str(tmp_path)}, "corpus": {},
                                      "translation": {}})
    assert used["source"] == "run" and used["order"] == scorer.order and m["table2"]["best"].startswith(str(scorer.order))
