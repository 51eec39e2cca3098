"""Model mixing: SRILM's static merge and -bayes 0 mixture (golden group F of reference/srilm2),
MixtureScorer over any Scorers, EM for the weights, and planning with a mixture."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import shared_path
from motionlm.errors import ConfigError
from motionlm.lm.mixture import MixtureScorer, fit_mixture_weights
from motionlm.lm.ngram import NgramLM, estimate
from motionlm.lm.ngram.arpa import arpa_text
from motionlm.lm.ngram.counts import read_text
from motionlm.lm.ngram.mix import (
    dynamic_mixture, format_tags, merge_static, mixture_token_tags, ngram_orders_used, srilm_mix_weights,
)
from motionlm.lm.scoring import EOS, Vocabulary, perplexity
from test_ngram_golden import parse_arpa_entries

CORPORA = [pytest.param("sp", id="sp"), pytest.param("doc", id="doc", marks=pytest.mark.slow)]
_P_LINE = re.compile(r"^\tp\( (\S+) \| .*\) \t= ((?:\[[^\]]+\])+) (\S+) \[ (\S+) \]$")


def _ref(corpus: str, tag: str, name: str):
    return shared_path("reference", "srilm2", f"{corpus}.F.{tag}.{name}")


def _components(corpus: str, tag: str) -> list[NgramLM]:
    # as `ngram -order 3 -lm out/a.arpa -mix-lm out/b.arpa` reads them (text -> float32)
    return [NgramLM.read_arpa(_ref(corpus, tag, f"{x}.arpa"), order=3) for x in ("a", "b")]


def _test_sentences(corpus: str) -> list[list[str]]:
    return read_text(shared_path("reference", "srilm2", "corpora", f"{corpus}.test"))[0]


def _golden_words(path) -> list[tuple[str, str, str, str]]:
    """(word, tags, probability, log10 probability) of every ``p( w | ...)`` line of a -debug 2 output."""
    out = []
    for line in path.read_text().split("\n"):
        if line.startswith("\tp( "):
            m = _P_LINE.match(line)
            assert m, line
            out.append(m.groups())
    return out


def _g7(x: float) -> str:
    return "-inf" if x == -math.inf else f"{x:.7g}"


def _our_words(scorer, sents, tags) -> list[tuple[str, str, str, str]]:
    res = perplexity(scorer, sents, per_token=True)
    vocab = scorer.vocab
    out = []
    i = 0
    for si, s in enumerate(sents):
        for j, w in enumerate([*s, EOS]):
            lp = res.tokens[i].log10_prob
            i += 1
            p = 0.0 if lp == -math.inf else math.exp(lp * math.log(10.0))
            out.append((w if w in vocab else "<unk>", format_tags(tags[si][j]), _g7(p), _g7(lp)))
    return out


def _assert_arpa_matches(ours: str, golden: str) -> None:
    head = lambda t: [ln for ln in t.split("\n") if ln.startswith("ngram ")]  # noqa: E731
    assert head(ours) == head(golden)
    got, exp = parse_arpa_entries(ours), parse_arpa_entries(golden)
    assert set(got) == set(exp)
    for g, (p, b) in exp.items():
        q, c = got[g]
        assert q == pytest.approx(p, rel=1e-6, abs=1e-6), g
        assert (b is None) == (c is None), g
        if b is not None:
            assert c == pytest.approx(b, rel=1e-6, abs=1e-6), g


# ---- golden group F: static merge, -write-lm, -bayes 0 ---------------------------------------
@pytest.mark.parametrize("corpus", CORPORA)
def test_static_mixture_ppl_matches_srilm(corpus):
    a, b = _components(corpus, "mix")
    mix = merge_static([a, b], srilm_mix_weights(0.3), order=3)
    sents = _test_sentences(corpus)
    out = perplexity(mix, sents).srilm_summary(f"{corpus}.test")
    assert out + "\n" == _ref(corpus, "mix", "3.out").read_text()
    assert _our_words(mix, sents, [[(n,) for n in row] for row in ngram_orders_used(mix, sents)]) == \
        _golden_words(_ref(corpus, "mix", "3.debug2"))


@pytest.mark.parametrize("corpus", CORPORA)
def test_static_mixture_written_model_matches_srilm(corpus, tmp_path):
    a, b = _components(corpus, "mixwrite")
    log: list[str] = []
    mix = merge_static([a, b], srilm_mix_weights(0.3), order=3, log=log)
    assert log == []  # SRILM printed no warnings for these
    _assert_arpa_matches(arpa_text(mix), _ref(corpus, "mixwrite", "mix.arpa").read_text())
    mix.write_arpa(tmp_path / "mix.arpa")
    back = NgramLM.read_arpa(tmp_path / "mix.arpa", order=3)  # line 4: ngram -order 3 -lm out/mix.arpa -ppl
    sents = _test_sentences(corpus)
    assert perplexity(back, sents).srilm_summary(f"{corpus}.test") + "\n" == _ref(corpus, "mixwrite", "4.out").read_text()


@pytest.mark.parametrize("corpus", CORPORA)
def test_dynamic_mixture_matches_srilm_bayes0(corpus):
    a, b = _components(corpus, "mixdyn")
    mix = dynamic_mixture([a, b], srilm_mix_weights(0.3))
    sents = _test_sentences(corpus)
    assert perplexity(mix, sents).srilm_summary(f"{corpus}.test") + "\n" == _ref(corpus, "mixdyn", "3.out").read_text()
    words = _our_words(mix, sents, mixture_token_tags(mix, sents))
    assert words == _golden_words(_ref(corpus, "mixdyn", "3.debug2"))
    assert words[0][1] == "[2gram][2gram]" or corpus != "sp"


def test_static_and_dynamic_mixtures_differ_and_both_normalise():
    a, b = _components("sp", "mix")
    static = merge_static([a, b], [0.3, 0.7])
    dyn = dynamic_mixture([a, b], [0.3, 0.7])
    sents = _test_sentences("sp")[:5]
    assert perplexity(static, sents).logprob != perplexity(dyn, sents).logprob
    for scorer in (static, dyn):
        state = scorer.initial_state()
        states = [state]
        for tok in sents[0][:6]:
            state = scorer.advance(state, scorer.vocab.id(tok))
            states.append(state)
        rows = scorer.logprobs(states)
        np.testing.assert_allclose((10.0 ** rows).sum(axis=1), 1.0, atol=2e-6)


def test_srilm_mix_weights_follow_ngram_cc():
    assert srilm_mix_weights(0.3) == [0.3, 1.0 - 0.3]
    assert srilm_mix_weights(0.5, [0.2, 0.1]) == [0.5, 1.0 - 0.5 - 0.2 - 0.1, 0.2, 0.1]
    assert srilm_mix_weights() == [0.5, 0.5]


# ---- mixtures of models with different vocabularies and orders --------------------------------
TRAIN_A = [s.split() for s in ["x y z", "x z y x", "y y z x", "z x y", "x y y z z"]]
TRAIN_B = [s.split() for s in ["x y w", "w x y", "y w w x", "x x y w", "w y x"]]


def test_three_model_static_merge_is_a_normalised_union():
    a = estimate(TRAIN_A, order=3, smoothing="wb")
    b = estimate(TRAIN_B, order=2, smoothing="wb")
    c = estimate(TRAIN_A + TRAIN_B, order=1, smoothing="wb")
    mix = merge_static([a, b, c], srilm_mix_weights(0.5, [0.2]), order=3)
    assert set(mix.vocab.words) == {"w", "x", "y", "z"} and mix.order == 3
    assert mix.vocab == Vocabulary.build(["w", "x", "y", "z"])
    for k in (1, 2, 3):  # the union of the components' n-grams
        want = set()
        for lm in (a, b, c):
            if k <= lm.order:
                ids, _, _ = lm.ngrams(k)
                want |= {tuple(lm.vocab.token(int(t)) for t in row) for row in ids}
        ids, _, _ = mix.ngrams(k)
        assert {tuple(mix.vocab.token(int(t)) for t in row) for row in ids} == want
    rows = mix.logprobs([mix.initial_state(), mix.advance(mix.initial_state(), mix.vocab.id("z"))])
    np.testing.assert_allclose((10.0 ** rows).sum(axis=1), 1.0, atol=2e-6)
    # an explicit n-gram gets the interpolation of the components' back-off probabilities
    z_a = a.lookup([a.vocab.bos_id], a.vocab.id("z"))[0]  # b does not know z: probability 0
    z_c = c.lookup([], c.vocab.id("z"))[0]
    lp, n = mix.lookup([mix.vocab.bos_id], mix.vocab.id("z"))
    p2 = 0.5 * 10 ** z_a + 0.3 * 0.0 + 0.2 * 10 ** z_c
    assert n == 2  # <s> z is explicit in a
    assert lp == pytest.approx(math.log10(p2), abs=1e-6)


def test_mixture_of_different_vocabularies_uses_the_union():
    a = estimate(TRAIN_A, order=2, smoothing="wb")
    b = estimate(TRAIN_B, order=2, smoothing="wb", unk=True)  # open vocabulary: <unk> has a probability
    plain = MixtureScorer([a, b], [0.4, 0.6])
    srilm = MixtureScorer([a, b], [0.4, 0.6], srilm=True)
    assert plain.vocab == Vocabulary.build(["w", "x", "y", "z"])
    s0 = plain.initial_state()
    z, w = plain.vocab.id("z"), plain.vocab.id("w")
    pa = a.logprobs([a.initial_state()])[0]
    pb = b.logprobs([b.initial_state()])[0]
    row = plain.logprobs([s0])[0]
    # z is unknown to b: b's <unk> probability (MixtureScorer), or 0 (SRILM's shared vocabulary)
    assert row[z] == pytest.approx(math.log10(0.4 * 10 ** pa[a.vocab.id("z")] + 0.6 * 10 ** pb[b.vocab.unk_id]), abs=1e-12)
    assert srilm.logprobs([s0])[0][z] == pytest.approx(math.log10(0.4 * 10 ** pa[a.vocab.id("z")]), abs=1e-6)
    # w is unknown to the closed a: -inf there either way
    assert row[w] == pytest.approx(math.log10(0.6 * 10 ** pb[b.vocab.id("w")]), abs=1e-12)
    # perplexity: the vectorised path equals the step-by-step one
    test = [s.split() for s in ["x z w y", "q x y", "w z"]]
    for mix in (plain, srilm):
        fast = perplexity(mix, test, per_token=True)
        slow = perplexity(_NoFlat(mix), test, per_token=True)
        assert (fast.words, fast.oovs, fast.zeroprobs) == (slow.words, slow.oovs, slow.zeroprobs)
        np.testing.assert_allclose([t.log10_prob for t in fast.tokens], [t.log10_prob for t in slow.tokens], atol=1e-12)
    tags = mixture_token_tags(srilm, test)
    assert [len(t) for t in tags] == [5, 4, 3] and all(len(x) == 2 for row in tags for x in row)
    assert tags[0][1][1] == 0  # z: [OOV] for b


class _NoFlat:
    """A Scorer hiding flat_log10_probs, so perplexity takes the step-by-step path."""

    def __init__(self, inner):
        self.inner, self.vocab = inner, inner.vocab

    def initial_state(self):
        return self.inner.initial_state()

    def logprobs(self, states):
        return self.inner.logprobs(states)

    def advance(self, state, token):
        return self.inner.advance(state, token)


# ---- weights ---------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def two_ngrams():
    return estimate(TRAIN_A + TRAIN_B, order=3, smoothing="wb", interpolate=True, cutoffs="none"), \
        estimate(TRAIN_A + TRAIN_B, order=2, smoothing="wb")


@pytest.mark.parametrize("srilm", [False, True])
def test_weights_one_zero_equal_the_first_component_exactly(two_ngrams, srilm):
    a, b = two_ngrams
    mix = MixtureScorer([a, b], [1.0, 0.0], srilm=srilm)
    states = [mix.initial_state()]
    for t in ["x", "y", "z", "x"]:
        states.append(mix.advance(states[-1], mix.vocab.id(t)))
    assert np.array_equal(mix.logprobs(states), a.logprobs([s[0] for s in states]))
    test = [s.split() for s in ["x y z", "z z x w y", "q"]]
    assert perplexity(mix, test) == perplexity(a, test)
    assert perplexity(_NoFlat(mix), test) == perplexity(a, test)


@pytest.mark.parametrize("bad, words", [
    ([0.3], "one weight per component"),
    ([0.3, 0.6], "sum to"),
    ([1.2, -0.2], "in [0, 1]"),
    ([float("nan"), 1.0], "in [0, 1]"),
    (["a", "b"], "numbers"),
])
def test_bad_weights_raise_config_error(two_ngrams, bad, words):
    a, b = two_ngrams
    for build in (lambda: MixtureScorer([a, b], bad), lambda: merge_static([a, b], bad),
                  lambda: dynamic_mixture([a, b], bad)):
        with pytest.raises(ConfigError, match=re.escape(words)):
            build()
    with pytest.raises(ConfigError, match="at least two"):
        merge_static([a], [1.0])
    with pytest.raises(ConfigError, match="Scorer"):
        MixtureScorer([a, "not a model"], [0.5, 0.5])


# ---- EM ---------------------------------------------------------------------------------------
class _Unigram:
    """A fixed next-token distribution (a unigram model) as a Scorer."""

    def __init__(self, probs: dict[str, float]):
        self.vocab = Vocabulary.build([t for t in probs if t != EOS])
        self.row = np.full(len(self.vocab), -np.inf)
        for t, p in probs.items():
            self.row[self.vocab.id(t)] = math.log10(p)

    def initial_state(self):
        return ()

    def logprobs(self, states):
        return np.tile(self.row, (len(states), 1))

    def advance(self, state, token):
        return ()


P1 = {"a": 0.5, "b": 0.3, "c": 0.1, "d": 0.05, EOS: 0.05}
P2 = {"a": 0.05, "b": 0.1, "c": 0.3, "d": 0.5, EOS: 0.05}


def _sample(n_sents: int, w1: float, seed: int) -> list[list[str]]:
    rng = np.random.default_rng(seed)
    toks = list(P1)
    mix = np.array([w1 * P1[t] + (1 - w1) * P2[t] for t in toks])
    out = []
    while len(out) < n_sents:
        s = []
        while True:
            t = toks[rng.choice(len(toks), p=mix)]
            if t == EOS:
                break
            s.append(t)
        if s:
            out.append(s)
    return out


def test_em_recovers_known_weights_and_increases_likelihood_monotonically():
    comps = [_Unigram(P1), _Unigram(P2)]
    held_out = _sample(400, 0.3, seed=1)
    fit = fit_mixture_weights(comps, held_out, init=[0.9, 0.1], tol=1e-9)
    assert fit.converged and fit.iterations > 2
    assert fit.weights[0] == pytest.approx(0.3, abs=0.04) and sum(fit.weights) == pytest.approx(1.0)
    assert all(b >= a - 1e-9 for a, b in zip(fit.log10_likelihood, fit.log10_likelihood[1:]))
    assert fit.ppl[-1] < fit.ppl[0]
    # the fitted weights' likelihood is the mixture's perplexity on the same text
    res = perplexity(MixtureScorer(comps, fit.weights), held_out)
    assert res.denominator == fit.n_tokens and res.ppl == pytest.approx(fit.ppl[-1], rel=1e-9)


def test_em_never_does_worse_than_either_component(two_ngrams):
    a, b = two_ngrams
    held_out = [s.split() for s in ["x y z w", "w x z y", "y z z", "x w w y z"]]
    fit = fit_mixture_weights([a, b], held_out)
    best = min(perplexity(a, held_out).ppl, perplexity(b, held_out).ppl)
    assert fit.ppl[-1] <= best * (1 + 1e-9)


def test_em_refuses_held_out_data_no_component_scores():
    comps = [_Unigram(P1), _Unigram(P2)]
    with pytest.raises(ConfigError, match="no held-out token"):
        fit_mixture_weights(comps, [])
    with pytest.raises(ConfigError, match="sum to"):
        fit_mixture_weights(comps, [["a"]], init=[0.2, 0.2])


# ---- neural + n-gram, perplexity and the planner ----------------------------------------------
@pytest.fixture(scope="module")
def pose_setup():
    from motionlm.planning import TranslationModel, paper_task
    from conftest import default_corpus

    corpus, catalogue = default_corpus(0)
    sents = corpus.token_lists()
    tm = TranslationModel().fit(corpus)
    task = paper_task(1, catalogue.representatives_)
    return sents, tm, task


def test_mixture_of_two_ngrams_plans_a_paper_task(pose_setup):
    from motionlm.planning import Problem, astar, validate

    sents, tm, task = pose_setup
    a = estimate(sents, order=3, smoothing="kn", interpolate=True)
    b = estimate(sents, order=2, smoothing="wb")
    for mix in (MixtureScorer([a, b], [0.6, 0.4]), dynamic_mixture([a, b], [0.6, 0.4]),
                merge_static([a, b], [0.6, 0.4])):
        plan = astar(Problem(task, mix, tm))
        assert validate(plan, task, translation=tm, scorer=mix) == []


def test_mixture_of_an_ngram_and_an_lstm_scores_and_plans(pose_setup):
    from motionlm.lm.neural import NeuralConfig, NeuralScorer, train
    from motionlm.planning import Problem, beam, validate

    sents, tm, task = pose_setup
    train_s, held_out = sents[:120], sents[120:]
    ngram = estimate(train_s, order=3, smoothing="wb")
    cfg = NeuralConfig(kind="lstm", d_model=16, n_layers=1, dropout=0.1, lr=0.01, epochs=2, batch_size=16,
                       patience=5, warmup_steps=2, progress=False)
    result = train(train_s, cfg, seed=0)
    lstm = NeuralScorer(result.model, result.vocab, result.config)
    fit = fit_mixture_weights([ngram, lstm], held_out)
    assert all(b >= a - 1e-9 for a, b in zip(fit.log10_likelihood, fit.log10_likelihood[1:]))
    mix = MixtureScorer([ngram, lstm], fit.weights)
    assert hasattr(mix, "flat_log10_probs")
    fast = perplexity(mix, held_out, per_token=True)
    slow = perplexity(_NoFlat(mix), held_out, per_token=True)
    np.testing.assert_allclose([t.log10_prob for t in fast.tokens], [t.log10_prob for t in slow.tokens], atol=1e-9)
    assert fast.ppl == pytest.approx(fit.ppl[-1], rel=1e-9)
    assert fast.ppl <= min(perplexity(ngram, held_out).ppl, perplexity(lstm, held_out).ppl) * (1 + 1e-9)
    first = MixtureScorer([lstm, ngram], [1.0, 0.0])  # exact: the LSTM's own rows
    st = first.advance(first.initial_state(), first.vocab.id(held_out[0][0]))
    assert np.array_equal(first.logprobs([st]), lstm.logprobs([st[0]]))
    plan = beam(Problem(task, mix, tm), heuristic="penalty")
    assert validate(plan, task, translation=tm, scorer=mix) == []


@settings(max_examples=60, deadline=None)
@given(st.data())
def test_static_merge_of_any_small_models_is_normalised(data):
    """Random corpora, orders 1-4, empty higher orders (cutoffs) included: the merge never fails
    and every context's distribution sums to 1. (Witten-Bell and absolute discounting: SRILM's
    Good-Turing itself leaves some contexts of such tiny corpora unnormalised, a -99 bow where the
    numerator is negative, and the merge keeps what its components say.)"""
    vocab = [f"w{i}" for i in range(data.draw(st.integers(2, 6)))]
    sents = data.draw(st.lists(st.lists(st.sampled_from(vocab), min_size=1, max_size=6), min_size=1, max_size=8))
    lms = []
    for _ in range(data.draw(st.integers(2, 3))):
        order = data.draw(st.integers(1, 4))
        lms.append(estimate(sents, order=order, smoothing=data.draw(st.sampled_from(["wb", "cdiscount"])),
                            cutoffs=data.draw(st.sampled_from(["default", "none"]))))
    merged = merge_static(lms, [1.0 / len(lms)] * len(lms))
    st_ = merged.initial_state()
    for w in [merged.vocab.eos_id] + [merged.vocab.id(v) for v in vocab if v in merged.vocab][:2]:
        row = 10 ** merged.logprobs([st_])[0]
        assert abs(row.sum() - 1.0) < 1e-4
        if w != merged.vocab.eos_id:
            st_ = merged.advance(st_, w)
