"""Neural pose LMs behind the Scorer protocol: incremental scoring, the prefix cache, checkpoints, bad input."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from motionlm.errors import CheckpointError, ConfigError, InvalidRecordError, UnknownTokenError
from motionlm.lm.neural import (
    EmptyTrainingSetError,
    NeuralConfig,
    NeuralScorer,
    build_model,
    fit_from_config,
    load_scorer,
    save_checkpoint,
    train,
)
from motionlm.lm.neural.training import build_vocabulary, make_logit_mask
from motionlm.lm.scoring import Scorer, perplexity, sequence_log10_prob

KINDS = ("lstm", "transformer")
SENTENCES = [
    "LFRF_1 LF_1 LFRF_2 RF_1 LFRF_1".split(),
    "LFRF_1 RF_1 LFRF_2 LF_1 LFRF_2 RF_2 LFRF_1".split(),
    "LFRF_1 LF_1 LFRF_2 RF_2 LFRF_1".split(),
    "LFRF_1 LFRFLH_1 LFLH_1 LFRFLH_1 RF_1 LFRF_1".split(),
    "LFRF_2 RF_1 LFRF_1 LF_1 LFRF_2".split(),
    "LFRF_1 LF_2 LFRF_1".split(),
]


def tiny(kind: str, **over) -> NeuralConfig:
    base = dict(kind=kind, d_model=16, n_layers=2, n_heads=2, d_ff=32, dropout=0.1, lr=0.01, epochs=3,
                batch_size=2, patience=5, warmup_steps=2, progress=False)
    base.update(over)
    return NeuralConfig(**base)


@pytest.fixture(scope="module", params=KINDS)
def trained(request) -> NeuralScorer:
    result = train(SENTENCES, tiny(request.param), seed=0)
    return NeuralScorer(result.model, result.vocab, result.config)


def ids(scorer: NeuralScorer, sentence: list[str]) -> list[int]:
    return [scorer.vocab.id(t) for t in sentence]


# ---- the Scorer protocol ---------------------------------------------------------------------------
def test_neural_scorer_implements_the_scorer_protocol(trained):
    assert isinstance(trained, Scorer)
    rows = trained.logprobs([trained.initial_state()])
    assert rows.shape == (1, len(trained.vocab)) and rows.dtype == np.float64


def test_every_row_is_a_distribution_without_bos_or_unk(trained):
    state = trained.advance(trained.initial_state(), trained.vocab.id("LFRF_1"))
    rows = trained.logprobs([trained.initial_state(), state])
    np.testing.assert_allclose((10.0 ** rows).sum(axis=1), 1.0, atol=1e-12)
    assert np.all(rows[:, trained.vocab.bos_id] == -np.inf)
    assert np.all(rows[:, trained.vocab.unk_id] == -np.inf)  # closed vocabulary
    words = [trained.vocab.id(w) for w in trained.vocab.words] + [trained.vocab.eos_id]
    assert np.all(np.isfinite(rows[:, words]))


def test_open_vocabulary_gives_unk_a_probability():
    result = train(SENTENCES, tiny("lstm", open_vocab=True, epochs=1), seed=0)
    scorer = NeuralScorer(result.model, result.vocab, result.config)
    row = scorer.logprobs([scorer.initial_state()])[0]
    assert math.isfinite(row[scorer.vocab.unk_id]) and row[scorer.vocab.bos_id] == -np.inf


def lockstep_log10_probs(scorer, sentences: list[list[str]]) -> list[float]:
    """Every token's and </s>'s log10 P, all sentences advanced together: one logprobs call per position."""
    seqs = [ids(scorer, s) + [scorer.vocab.eos_id] for s in sentences]
    states = [scorer.initial_state() for _ in seqs]
    scores: list[list[float]] = [[] for _ in seqs]
    for pos in range(max(len(q) for q in seqs)):
        active = [i for i, q in enumerate(seqs) if pos < len(q)]
        rows = scorer.logprobs([states[i] for i in active])
        for row, i in zip(rows, active):
            scores[i].append(float(row[seqs[i][pos]]))
            states[i] = scorer.advance(states[i], seqs[i][pos])
    return [x for per in scores for x in per]


@pytest.mark.parametrize("sentence", SENTENCES[:3] + [[]])
def test_step_by_step_scoring_equals_one_full_forward_pass_unbatched(trained, sentence):
    state, steps = trained.initial_state(), []
    for tok in ids(trained, sentence) + [trained.vocab.eos_id]:
        steps.append(trained.logprobs([state])[0, tok])
        state = trained.advance(state, tok)
    full = trained.sentence_log10_probs([ids(trained, sentence) + [trained.vocab.eos_id]])[0]
    np.testing.assert_allclose(steps, full, atol=1e-5)
    assert abs(sequence_log10_prob(trained, sentence) - full.sum()) < 1e-5


def test_step_by_step_scoring_equals_one_full_forward_pass_batched(trained):
    fresh = NeuralScorer(trained.model, trained.vocab, trained.config)
    stepwise = lockstep_log10_probs(fresh, SENTENCES)
    full = np.concatenate(trained.sentence_log10_probs([ids(trained, s) + [trained.vocab.eos_id] for s in SENTENCES]))
    np.testing.assert_allclose(stepwise, full, atol=1e-5)
    # perplexity() (which takes the full-forward path) agrees with the step-by-step sum
    assert abs(perplexity(trained, SENTENCES).logprob - sum(stepwise)) < 1e-5
    # and a fresh scorer answering a batch of 64 mixed-length states gives each row as alone
    rng = np.random.default_rng(0)
    states = []
    for _ in range(64):
        s = SENTENCES[rng.integers(len(SENTENCES))]
        states.append(tuple(ids(trained, s[: rng.integers(len(s) + 1)])))
    fresh = NeuralScorer(trained.model, trained.vocab, trained.config)
    batched = fresh.logprobs(states)
    for state, row in zip(states[:10], batched[:10]):
        alone = NeuralScorer(trained.model, trained.vocab, trained.config).logprobs([state])[0]
        np.testing.assert_allclose(row, alone, atol=1e-9)


@settings(max_examples=25, deadline=None)
@given(st.lists(st.integers(min_value=3, max_value=9), max_size=12), st.sampled_from(KINDS))
def test_chained_steps_equal_batched_sequence_score(tokens, kind):
    scorer = _untrained(kind)
    total, state = 0.0, scorer.initial_state()
    for tok in tokens:
        total += scorer.logprobs([state])[0, tok]
        state = scorer.advance(state, tok)
    total += scorer.logprobs([state])[0, scorer.vocab.eos_id]
    assert math.isclose(total, scorer.batch_log10_prob([tokens])[0], abs_tol=1e-9)


_UNTRAINED: dict[str, NeuralScorer] = {}


def _untrained(kind: str) -> NeuralScorer:
    if kind not in _UNTRAINED:
        vocab = build_vocabulary(SENTENCES)
        torch.manual_seed(1)
        model = build_model(tiny(kind), len(vocab), make_logit_mask(vocab, open_vocab=False))
        _UNTRAINED[kind] = NeuralScorer(model, vocab, tiny(kind))
    return _UNTRAINED[kind]


def test_a_prefix_is_computed_once_and_reused_by_every_extension(trained):
    scorer = NeuralScorer(trained.model, trained.vocab, trained.config)
    a, b = scorer.vocab.id("LFRF_1"), scorer.vocab.id("LF_1")
    s1 = scorer.advance(scorer.initial_state(), a)
    s2 = scorer.advance(s1, b)
    scorer.logprobs([s2])  # computes (), (a,), (a, b): three positions
    assert scorer.n_positions_computed == 3
    scorer.logprobs([s1, s2, scorer.initial_state()])  # all cached
    assert scorer.n_positions_computed == 3
    siblings = [scorer.advance(s1, t) for t in range(3, len(scorer.vocab))]
    scorer.logprobs(siblings)  # one batched step from the cached parent
    assert scorer.n_positions_computed == 3 + len(siblings) - 1  # (a, b) was already cached
    assert scorer.n_network_calls == 4
    assert scorer.advance(s1, b) == s2 and hash(scorer.advance(s1, b)) == hash(s2)  # mergeable states


def test_oov_test_words_are_excluded_and_counted_like_srilm(trained):
    result = perplexity(trained, [["LFRF_1", "NEVER_SEEN", "LF_1"]])
    assert (result.words, result.oovs, result.sentences) == (3, 1, 1)
    assert result.denominator == 3  # W - O + S


def test_advance_rejects_bos_and_ids_outside_the_vocabulary(trained):
    with pytest.raises(UnknownTokenError, match="<s>"):
        trained.advance(trained.initial_state(), trained.vocab.bos_id)
    with pytest.raises(UnknownTokenError, match=str(len(trained.vocab))):
        trained.advance(trained.initial_state(), len(trained.vocab))


# ---- checkpoints -----------------------------------------------------------------------------------
@pytest.mark.parametrize("kind", KINDS)
def test_checkpoint_round_trip_loads_with_weights_only_and_scores_identically(tmp_path, kind):
    scorer = fit_from_config({**tiny(kind).to_dict()}, SENTENCES, seed=0, run_dir=tmp_path)
    obj = torch.load(tmp_path / "model.pt", weights_only=True)
    assert obj["vocab"] == list(scorer.vocab.tokens) and obj["config"]["kind"] == kind
    loaded = load_scorer(tmp_path / "model.pt")
    assert loaded.vocab == scorer.vocab
    np.testing.assert_array_equal(loaded.batch_log10_prob([[3, 4, 5]]), scorer.batch_log10_prob([[3, 4, 5]]))


@pytest.fixture(scope="module")
def lstm_checkpoint(tmp_path_factory):
    run_dir = tmp_path_factory.mktemp("lstm_ckpt")
    fit_from_config(tiny("lstm").to_dict(), SENTENCES, seed=0, run_dir=run_dir)
    return run_dir / "model.pt"


def test_corrupt_checkpoint_is_a_checkpoint_error_naming_the_file(tmp_path, lstm_checkpoint):
    truncated = tmp_path / "truncated.pt"
    truncated.write_bytes(lstm_checkpoint.read_bytes()[:200])
    with pytest.raises(CheckpointError, match="truncated.pt.*corrupt"):
        load_scorer(truncated)
    garbage = tmp_path / "garbage.pt"
    garbage.write_bytes(b"not a checkpoint at all")
    with pytest.raises(CheckpointError, match="garbage.pt"):
        load_scorer(garbage)
    with pytest.raises(CheckpointError, match="no such checkpoint"):
        load_scorer(tmp_path / "missing.pt")


def test_a_pickled_module_is_refused(tmp_path):
    path = tmp_path / "module.pt"
    torch.save(torch.nn.Linear(2, 2), path)  # a whole pickled module, not a state_dict
    with pytest.raises(CheckpointError, match="module.pt"):
        load_scorer(path)


def test_checkpoint_of_another_architecture_is_refused(tmp_path, lstm_checkpoint):
    obj = torch.load(lstm_checkpoint, weights_only=True)
    obj["config"] = {**obj["config"], "kind": "transformer"}  # LSTM weights under a Transformer config
    forged = tmp_path / "forged.pt"
    save_checkpoint(forged, {k: v for k, v in obj.items() if k not in ("format", "version")})
    with pytest.raises(CheckpointError, match="forged.pt: the weights do not fit a TransformerLM"):
        load_scorer(forged)
    cfg = {**tiny("transformer").to_dict(), "checkpoint": str(lstm_checkpoint)}
    with pytest.raises(CheckpointError, match="holds a lstm model, but model.kind is 'transformer'"):
        fit_from_config(cfg, SENTENCES, seed=0, run_dir=None)


def test_checkpoint_of_another_vocabulary_is_refused(lstm_checkpoint):
    cfg = {**tiny("lstm").to_dict(), "checkpoint": str(lstm_checkpoint)}
    assert fit_from_config(cfg, SENTENCES, seed=0, run_dir=None).vocab == build_vocabulary(SENTENCES)
    other = SENTENCES[:-1] + [["LFRF_1", "RFRH_9"]]
    with pytest.raises(CheckpointError, match=r"vocabulary .* not the one .*\['RFRH_9'\]"):
        fit_from_config(cfg, other, seed=0, run_dir=None)


# ---- bad input and configuration -------------------------------------------------------------------
def test_an_empty_fold_is_a_specific_error():
    with pytest.raises(EmptyTrainingSetError, match="empty fold"):
        train([], tiny("lstm"), seed=0)
    with pytest.raises(EmptyTrainingSetError, match="all 2 sentences are empty"):
        train([[], []], tiny("lstm"), seed=0)
    assert issubclass(EmptyTrainingSetError, ValueError)


def test_sentence_boundaries_inside_a_sentence_are_refused():
    with pytest.raises(InvalidRecordError, match=r"train_sentences\[1\] token 0: '<s>'"):
        train([["LFRF_1"], ["<s>", "LFRF_1"]], tiny("lstm"), seed=0)
    with pytest.raises(InvalidRecordError, match="got the string"):
        train(["LFRF_1 LF_1"], tiny("lstm"), seed=0)


@pytest.mark.parametrize("cfg, message", [
    ({"kind": "gru"}, "model.kind: must be one of"),
    ({"kind": "lstm", "hidden": 64}, "model.hidden: Key 'hidden' not in 'LSTMConfig'"),
    ({"kind": "lstm", "d_model": "sixty"}, "model.d_model: Value 'sixty' of type 'str' could not be converted to Integer"),
    ({"kind": "lstm", "d_model": 6.5}, "model.d_model: Value '6.5' of type 'float' could not be converted to Integer"),
    ({"kind": "lstm", "open_vocab": "maybe"}, "model.open_vocab: Value 'maybe' is not a valid bool"),
    ({"kind": "lstm", "dropout": 1.5}, r"model.dropout: must be in \[0, 1\)"),
    ({"kind": "transformer", "d_model": 30, "n_heads": 4}, "multiple of model.n_heads"),
    ({"d_model": 64}, "model.kind: must be one of"),
])
def test_bad_configs_name_the_key(cfg, message):
    with pytest.raises(ConfigError, match=message):
        NeuralConfig.from_mapping(cfg)


def test_conf_presets_are_valid_neural_configs():
    from conftest import compose_app
    from motionlm.lm.neural.config import LSTMConfig, TransformerConfig

    for kind, cls in (("lstm", LSTMConfig), ("transformer", TransformerConfig)):
        cfg = compose_app("train", [f"model={kind}"])["model"]
        assert NeuralConfig.from_mapping(cfg) == cls() and cls().kind == kind and cfg["checkpoint"] is None


def test_the_python_example_in_docs_runs(tmp_path):
    from conftest import shared_path

    doc = (Path(__file__).resolve().parents[1] / "docs" / "neural.md").read_text()
    block = doc.split("<!-- START neural_api -->")[1].split("<!-- END neural_api -->")[0]
    code = block.split("```python")[1].split("```")[0]
    env = {"SHAPEPOSE_TXT": shared_path("reference", "srilm", "corpora", "shapepose.txt"), "RUN_DIR": tmp_path}
    exec(compile(code, "docs/neural.md", "exec"), env)
    assert env["rows"].shape == (2, len(env["scorer"].vocab)) and (tmp_path / "model.pt").exists()


@pytest.mark.parametrize("kind", KINDS)
def test_the_model_factory_trains_and_loads_neural_models(tmp_path, kind):
    from motionlm.lm import factory

    cfg = {**tiny(kind, epochs=1).to_dict()}
    fitted = factory.fit_scorer(cfg, SENTENCES, seed=0, run_dir=tmp_path)
    loaded = factory.load_scorer({**cfg, "checkpoint": str(tmp_path / "model.pt")})
    assert isinstance(fitted, NeuralScorer) and loaded.vocab == fitted.vocab
    np.testing.assert_allclose(perplexity(loaded, SENTENCES).ppl, perplexity(fitted, SENTENCES).ppl, rtol=1e-12)


def test_a_bounded_cache_drops_old_prefixes_without_changing_any_score(trained):
    reference = lockstep_log10_probs(NeuralScorer(trained.model, trained.vocab, trained.config), SENTENCES)
    small = NeuralScorer(trained.model, trained.vocab, trained.config, max_cache_mb=0.002)
    bounded = lockstep_log10_probs(small, SENTENCES)
    assert small.cache_mb <= 0.002
    np.testing.assert_allclose(bounded, reference, atol=1e-12)
    state = ()
    for tok in ids(small, SENTENCES[0]):  # a short sentence: its prefixes are the oldest
        state = small.advance(state, tok)
    before = small.n_positions_computed
    small.logprobs([state])  # its ancestors were dropped: recomputed from the root
    assert small.n_positions_computed > before + 1
