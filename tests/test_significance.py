"""Paired significance of model comparisons (motionlm.study.significance) and its use in compare."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest

from motionlm.corpus import PoseCorpus, PoseSentence
from motionlm.lm.crossval import cross_validate
from motionlm.lm.factory import fit_scorer
from motionlm.study import significance as sig
from motionlm.study.compare import model_table, scan_runs, significance_table, write_comparison
from motionlm.study.jobs import CVSettings, run_cv_job


def _from_lists(lists):
    return PoseCorpus([PoseSentence.from_tokens(t) for t in lists])


def _table(label, lp, n=None):
    lp = np.atleast_2d(np.asarray(lp, dtype=float))
    k = lp.shape[1]
    return sig.SentenceTable(label, np.arange(k), lp, np.asarray(n if n is not None else np.full(k, 10)))


def test_identical_models_p_is_one_and_interval_is_zero():
    rng = np.random.default_rng(3)
    lp = -rng.uniform(5, 20, size=80)
    row = sig.compare_pair(_table("a", lp), _table("b", lp.copy()), seed=0, n_boot=2000, n_perm=2000)
    assert row["p_value"] == 1.0
    assert row["delta_log10_prob_per_token"] == 0.0
    assert row["ci_low"] == 0.0 and row["ci_high"] == 0.0
    assert not sig.is_significant(row)
    assert "not significant" in sig.describe(row)


def test_bootstrap_interval_covers_a_known_difference():
    """Model b = model a minus a known per-token shift plus noise: the interval covers the shift
    in (about) 95 % of constructed corpora, and the test finds the difference."""
    true = 0.05
    covered, significant = 0, 0
    trials = 60
    for t in range(trials):
        rng = np.random.default_rng(100 + t)
        n = rng.integers(5, 40, size=120)
        a = -0.6 * n + rng.normal(0, 1.0, size=120)
        b = a - true * n + rng.normal(0, 1.0, size=120)
        # the population difference per token is `true`: the sample's own can differ by noise
        row = sig.compare_pair(_table("a", a, n), _table("b", b, n), seed=t, n_boot=2000, n_perm=500)
        covered += row["ci_low"] <= true <= row["ci_high"]
        significant += sig.is_significant(row)
    assert covered >= 0.85 * trials
    assert significant >= 0.9 * trials


def test_seed_spread_widens_the_interval_and_can_remove_significance():
    rng = np.random.default_rng(0)
    n = np.full(100, 20)
    base = -0.6 * n + rng.normal(0, 0.05, size=100)
    ngram = base - 0.01 * n  # deterministic: one seed
    # three seeds whose mean beats the n-gram by 0.01 per token, with a seed spread of 0.03 per token
    seeds_wide = np.stack([base + s * n for s in (-0.03, 0.0, 0.03)])
    seeds_tight = np.stack([base + s * n for s in (-0.0005, 0.0, 0.0005)])
    wide = sig.compare_pair(_table("lstm", seeds_wide, n), _table("ngram", ngram, n), seed=1, n_boot=4000, n_perm=1000)
    tight = sig.compare_pair(_table("lstm", seeds_tight, n), _table("ngram", ngram, n), seed=1, n_boot=4000, n_perm=1000)
    assert wide["delta_log10_prob_per_token"] == pytest.approx(0.01, abs=1e-9)
    assert (wide["ci_high"] - wide["ci_low"]) > 5 * (tight["ci_high"] - tight["ci_low"])
    assert sig.is_significant(tight)
    assert not sig.is_significant(wide)


def test_deterministic_by_seed():
    rng = np.random.default_rng(1)
    a, b = -rng.uniform(5, 9, 50), -rng.uniform(5, 9, 50)
    r1 = sig.compare_pair(_table("a", a), _table("b", b), seed=5, n_boot=500, n_perm=500)
    r2 = sig.compare_pair(_table("a", a), _table("b", b), seed=5, n_boot=500, n_perm=500)
    assert r1 == r2


def test_cv_records_sentence_scores_that_sum_to_the_fold_logprob():
    corpus = _from_lists([["A", "B", "A"], ["B", "A"], ["A", "A", "B"], ["B", "B"], ["A", "B"]] * 4)
    res = cross_validate(corpus, lambda train, fold: fit_scorer({"kind": "ngram", "order": 2, "smoothing": "wb"}, train),
                         n_folds=5)
    seen = set()
    for fr in res.folds:
        s = fr.sentences
        assert list(s.motion) == list(corpus.folds(5)[fr.fold].test)
        assert math.fsum(s.logprob) == pytest.approx(fr.result.logprob, abs=1e-9)
        assert sum(s.scored) == fr.result.denominator
        seen |= set(s.motion)
    assert seen == set(range(len(corpus)))


def _job(tmp_path, corpus, cfg, name, seed=0):
    return run_cv_job(corpus, cfg, run_dir=tmp_path / name, cv=CVSettings(n_folds=5, seed=seed), tensorboard=False)


def _corpus():
    rng = np.random.default_rng(0)
    sents = []
    for _ in range(60):
        cur, s = "A", []
        for _ in range(int(rng.integers(4, 12))):
            cur = {"A": "B", "B": "C" if rng.random() < 0.7 else "A", "C": "A"}[cur]
            s.append(cur)
        sents.append(s)
    return _from_lists(sents)


def test_compare_writes_significance_csv_with_the_contract_columns(tmp_path):
    corpus = _corpus()
    for order in (1, 2, 3):
        _job(tmp_path / "sweep", corpus, {"kind": "ngram", "order": order, "smoothing": "wb"}, f"o{order}")
    df = scan_runs([tmp_path / "sweep"])
    out = write_comparison(df, tmp_path / "cmp", figure=False)
    table = pd.read_csv(out.files["significance_csv"])
    assert list(table.columns) == sig.SIGNIFICANCE_COLUMNS
    assert len(table) == 2  # the other n-grams against the best one
    assert set(table["n_sentences"]) == {60}
    assert (table["p_value"] > 0).all() and (table["p_value"] <= 1).all()
    # order 1 (unigram) is clearly worse than the best on this Markov text
    uni = table[table["model_b"].str.startswith("1-gram")].iloc[0]
    assert uni["delta_log10_prob_per_token"] > 0 and sig.is_significant(uni)
    assert "significance_md" in out.files and "beats" in out.files["significance_md"].read_text()


def test_seeds_are_grouped_into_one_model(tmp_path):
    corpus = _corpus()
    cfg = {"kind": "ngram", "order": 2, "smoothing": "wb"}
    for seed in (0, 1, 2):
        _job(tmp_path, corpus, cfg, f"seed{seed}", seed=seed)
    df = scan_runs([tmp_path])
    assert len(df) == 3  # seeds are not duplicates of each other
    models = model_table(df)
    assert len(models) == 1 and models.iloc[0]["seeds"] == 3
    assert models.iloc[0]["seed_sd"] == pytest.approx(0.0, abs=1e-12)  # an n-gram draws no numbers


def test_identical_models_in_compare_are_not_significant(tmp_path):
    corpus = _corpus()
    cfg = {"kind": "ngram", "order": 2, "smoothing": "wb"}
    _job(tmp_path, corpus, cfg, "x")
    # SRILM's default cutoffs keep every uni- and bigram: the same model under another label
    _job(tmp_path, corpus, {**cfg, "cutoffs": "none"}, "y")
    df = scan_runs([tmp_path])
    table, notes = significance_table(df, seed=0, n_boot=500, n_perm=500)
    assert notes == [] and len(table) == 1
    row = table.iloc[0]
    assert row["p_value"] == 1.0 and row["delta_log10_prob_per_token"] == 0.0


def test_runs_without_sentence_scores_are_left_out_with_a_note(tmp_path):
    corpus = _corpus()
    for order in (1, 2):
        _job(tmp_path, corpus, {"kind": "ngram", "order": order, "smoothing": "wb"}, f"o{order}")
    path = tmp_path / "o1" / "metrics.json"
    m = json.loads(path.read_text())
    for f in m["folds"]:
        f.pop("sentence_scores")
    path.write_text(json.dumps(m))
    df = scan_runs([tmp_path])
    table, notes = significance_table(df, seed=0, n_boot=200, n_perm=200)
    assert table.empty and len(notes) == 1 and "1-gram" in notes[0]
