"""The main job run twice on the miniature configuration writes every section and gives the same
numbers (its own file, so that the test runner's file-level distribution runs it beside the other
long app tests)."""

from __future__ import annotations

import json

import pytest

from test_experiments_reproduce import MINIATURE, _reproduce_app, check_miniature_report


@pytest.mark.slow
def test_reproduce_app_miniature_writes_every_section_and_repeats(tmp_path):
    # every stage, with seeds and worker processes, on the miniature configuration (repeatability does
    # not need the full Table II: the main job's own run covers its size); run a is also the
    # miniature report's check
    proc = _reproduce_app(tmp_path / "a", *MINIATURE)
    check_miniature_report(tmp_path / "a", proc)
    _reproduce_app(tmp_path / "b", *MINIATURE)
    ma, mb = (json.loads((tmp_path / r / "metrics.json").read_text()) for r in ("a", "b"))
    for key in ("corpus", "table2", "plans", "neural_vs_ngram", "neural_vs_ngram_seed_sd", "sampling",
                "planning_quality", "learning_curve"):
        assert ma[key] == mb[key], key
