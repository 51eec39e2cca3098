"""Sampling from any Scorer (motionlm.lm.sampling) and the sampled-vs-real comparison."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from collections import Counter
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from motionlm.errors import ConfigError
from motionlm.lm.factory import fit_scorer
from motionlm.lm.sampling import sample
from motionlm.study.sampling import (SAMPLING_COLUMNS, impossible_transition, js_divergence, sampling_stats,
                                     support_family)

PROJECT_ROOT = Path(__file__).resolve().parents[1]
TRAIN = [["LFRF_1", "LF_1", "LFRF_2", "RF_1", "LFRF_1"], ["LFRF_1", "RF_1", "LFRF_2"],
         ["LFRF_2", "LF_1", "LFRF_1", "RFRH_1", "LFRFRH_1", "LFRF_1"], ["LF_1", "LFRF_2", "RF_1"]] * 3


def _bigram():
    return fit_scorer({"kind": "ngram", "order": 2, "smoothing": "wb"}, TRAIN)


def test_sampling_is_deterministic_by_seed_and_varies_with_it():
    lm = _bigram()
    a = sample(lm, 200, seed=3)
    assert a == sample(lm, 200, seed=3)
    assert a != sample(lm, 200, seed=4)
    words = set(lm.vocab.words)
    assert all(t in words for s in a for t in s)  # never <s>, </s> or <unk> inside a sentence


def test_sampled_bigram_statistics_converge_to_the_model():
    lm = _bigram()
    sents = sample(lm, 20000, seed=0)
    vocab = lm.vocab
    pairs = Counter()
    firsts = Counter()
    for s in sents:
        seq = ["<s>"] + s + ["</s>"]
        for a, b in zip(seq, seq[1:]):
            pairs[(a, b)] += 1
            firsts[a] += 1
    for ctx in ("<s>", "LFRF_1", "LF_1"):
        state = lm.initial_state() if ctx == "<s>" else lm.advance(lm.initial_state(), vocab.id(ctx))
        row = 10 ** np.asarray(lm.logprobs([state])[0])
        for b in ("LFRF_1", "LF_1", "RF_1", "LFRF_2", "</s>"):
            p_model = row[vocab.id(b)]
            # <unk> is never drawn: the model's distribution renormalised without it
            p_model /= 1 - row[vocab.unk_id]
            p_emp = pairs[(ctx, b)] / firsts[ctx]
            assert p_emp == pytest.approx(p_model, abs=0.02), (ctx, b)


def test_temperature_sharpens_and_flattens():
    lm = _bigram()
    cold = sample(lm, 300, seed=1, temperature=0.05)
    hot = sample(lm, 300, seed=1, temperature=5.0, max_length=30)
    assert len({tuple(s) for s in cold}) < len({tuple(s) for s in hot})
    assert all(len(s) <= 30 for s in hot)
    for bad in (0, -1.0, math.inf, math.nan):
        with pytest.raises(ConfigError, match="temperature"):
            sample(lm, 5, temperature=bad)
    with pytest.raises(ConfigError, match="n must"):
        sample(lm, -1)


def test_sampling_works_for_a_neural_scorer():
    torch = pytest.importorskip("torch")  # noqa: F841
    lm = fit_scorer({"kind": "lstm", "d_model": 8, "n_layers": 1, "epochs": 2, "progress": False, "num_threads": 1},
                    TRAIN, seed=0)
    a = sample(lm, 20, seed=0, max_length=40)
    assert a == sample(lm, 20, seed=0, max_length=40) and len(a) == 20


def test_impossible_successions_and_families():
    fams = {"LFRF", "LF", "RF", "LFRH", "LFLH", "LFRFRH"}
    assert support_family("LFRFRH_12") == "LFRFRH" and support_family("weird") == "weird"
    assert impossible_transition("LFRH_1", "LFLH_1", fams)  # a hand released while the other grasps
    assert impossible_transition("LFRF_1", "LFLHRH_1", fams)  # a support pose the corpus never shows
    assert not impossible_transition("LFRF_1", "LFRFRH_1", fams)
    assert not impossible_transition("LFRFRH_1", "LF_2", fams)  # foot and hand released together: possible
    assert js_divergence({"a": 1, "b": 1}, {"a": 2, "b": 2}) == 0.0
    assert js_divergence({"a": 1}, {"b": 1}) == pytest.approx(1.0)


def test_sampling_stats_of_the_corpus_itself():
    row = sampling_stats("copy", TRAIN, TRAIN, TRAIN)
    assert list(row) == SAMPLING_COLUMNS
    assert row["js_support_families"] == 0.0 and row["js_tokens"] == 0.0
    assert row["unseen_transition_share"] == 0.0
    assert row["mean_length"] == row["corpus_mean_length"]


def test_sample_app_from_a_saved_run(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("HYDRA_FULL_ERROR", "PROJECT_ROOT")}

    def app(script, *args):
        done = subprocess.run([sys.executable, str(PROJECT_ROOT / "experiments" / script), *args], cwd=tmp_path,
                              env=env, capture_output=True, text=True, timeout=600)
        assert done.returncode == 0, done.stdout[-1500:] + done.stderr[-2500:]
        return done

    sweep = tmp_path / "sweep"
    app("sweep.py", "model.order=3", f"hydra.run.dir={sweep}", "tensorboard=false")
    out = tmp_path / "sample"
    done = app("sample.py", f"model.from_run={sweep}", "n=300", "seed=0", f"hydra.run.dir={out}", "figure=false")
    assert "300 sentences from 3-gram wb" in done.stdout
    table = pd.read_csv(out / "sampling.csv")
    assert list(table.columns) == SAMPLING_COLUMNS and len(table) == 1
    lines = (out / "samples.txt").read_text().splitlines()
    assert len(lines) == 300
    again = tmp_path / "sample2"
    app("sample.py", f"model.from_run={sweep}", "n=300", "seed=0", f"hydra.run.dir={again}", "figure=false")
    assert (again / "samples.txt").read_text() == (out / "samples.txt").read_text()
