"""The main job run twice on a reduced configuration gives the same numbers (its own file, so that
the test runner's file-level distribution runs it beside the other long app tests)."""

from __future__ import annotations

import json

import pytest

from test_experiments_reproduce import _reproduce_app


@pytest.mark.slow
def test_reproduce_app_reduced_run_is_repeatable(tmp_path):
    # every stage, with seeds and worker processes, on a reduced sweep: repeatability does not need the
    # full Table II (the miniature test and the main job's own run cover its size)
    reduced = ["table2.orders=[2,3]", "table2.smoothing=[wb,kn]", "cv.n_folds=3", "plans.tasks=[1]",
               "+neural.overrides.epochs=1", "neural.seeds=2", "learning_curve.sizes=[70,140]", "learning_curve.n_folds=2",
               "learning_curve.neural_overrides={}", "learning_curve.seeds=1", "sampling.n=100", "planning.n_random=1"]
    _reproduce_app(tmp_path / "a", *reduced)
    _reproduce_app(tmp_path / "b", *reduced)
    ma, mb = (json.loads((tmp_path / r / "metrics.json").read_text()) for r in ("a", "b"))
    for key in ("corpus", "table2", "plans", "neural_vs_ngram", "neural_vs_ngram_seed_sd", "sampling",
                "planning_quality", "learning_curve"):
        assert ma[key] == mb[key], key
