"""The n-gram engine's API, Scorer behaviour, ARPA I/O, command lines and bad-input handling."""

from __future__ import annotations

import contextlib
import io
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import shared_path
from motionlm.errors import ArpaFormatError, ConfigError, EstimationError
from motionlm.lm.ngram import NgramLM, estimate
from motionlm.lm.ngram.cli import ngram_count_main, ngram_main
from motionlm.lm.ngram.counts import read_text
from motionlm.lm.scoring import Scorer, perplexity, sequence_log10_prob

TINY = [s.split() for s in ["a b c a b", "a c b", "b a c c", "a b c", "c a b a", "b b a c", "a b", "c c a b c"]]


def run_cli(fn, argv) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = fn(list(argv))
    return rc, out.getvalue(), err.getvalue()


def full_history_logprob(lm: NgramLM, history: list[int], word: int) -> float:
    return lm.lookup(history, word)[0]


# ------------------------------------------------------------------ API and Scorer protocol
def test_estimate_returns_a_scorer_with_the_requested_order_and_vocabulary():
    lm = estimate(TINY, order=3, smoothing="wb")
    assert isinstance(lm, Scorer)
    assert lm.order == 3
    assert set(lm.vocab.words) == {"a", "b", "c"}
    assert lm.ngram_counts() == {1: 5, 2: 14, 3: 6}


def test_lookup_follows_the_compat_page_example():
    """srilm-compat.md section 6: log P(a | <s> a) = p(a) + bow(a) + bow(<s> a) = -0.6690068."""
    lm = estimate(TINY, order=3, smoothing="wb")
    v = lm.vocab
    lp, n = lm.lookup([v.bos_id, v.id("a")], v.id("a"))
    assert n == 1
    assert f"{lp:.7g}" == "-0.6690068"
    state = lm.advance(lm.initial_state(), v.id("a"))
    assert lm.logprobs([state])[0, v.id("a")] == pytest.approx(lp, abs=0)


def test_states_are_the_shortest_context_that_still_matters():
    lm = estimate(TINY, order=3, smoothing="wb")
    v = lm.vocab
    s0 = lm.initial_state()
    assert s0 == (v.bos_id,)
    s = lm.advance(s0, v.id("a"))
    assert s == (v.bos_id, v.id("a"))  # "<s> a" is a context of a stored trigram
    s = lm.advance(s, v.id("c"))
    assert s == (v.id("c"),)  # "a c" extends to no stored trigram and has no bow: it is forgotten
    assert lm.advance((), v.eos_id) == ()  # nothing follows </s>


@settings(max_examples=25, deadline=None)
@given(st.lists(st.lists(st.sampled_from("abcde"), min_size=1, max_size=8), min_size=2, max_size=12),
       st.sampled_from(["wb", "gt"]), st.integers(2, 4), st.booleans(), st.integers(0, 2**31 - 1))
def test_minimal_states_score_exactly_like_the_full_history(sents, smoothing, order, interpolate, seed):
    lm = estimate(sents, order=order, smoothing=smoothing, interpolate=interpolate, cutoffs="none")
    rng = np.random.default_rng(seed)
    v = lm.vocab
    events = [i for i in range(len(v)) if v.token(i) not in ("<s>", "<unk>")]
    for _ in range(4):
        hist = [v.bos_id]
        state = lm.initial_state()
        for _ in range(6):
            row = lm.logprobs([state])[0]
            for w in events:
                assert row[w] == full_history_logprob(lm, hist, w)
            w = int(rng.choice([i for i in events if i != v.eos_id]))
            hist.append(w)
            state = lm.advance(state, w)
            assert len(state) <= order - 1


@pytest.mark.parametrize("unk", [False, True])
def test_batched_rows_and_vectorised_sentence_scores_equal_the_step_by_step_protocol(unk):
    sents, _ = read_text(shared_path("reference", "srilm", "corpora", "fold0.train"))
    test, _ = read_text(shared_path("reference", "srilm", "corpora", "fold0.test"))
    lm = estimate(sents, order=4, smoothing="kn", interpolate=True, unk=unk)
    v = lm.vocab
    test = test[:12] + [["sp001", "not_a_pose", "sp002", "sp003"]]
    states, step = [], []
    for s in test:
        st = lm.initial_state()
        for w in s + ["</s>"]:
            wid = v.get(w, v.unk_id)
            states.append(st)
            step.append(float(lm.logprobs([st])[0, wid]))  # one state at a time (cached rows)
            st = lm.advance(st, wid)
    lm._lp_cache.clear()
    batch = lm.logprobs(states)  # one batch, duplicates included
    ids = [[v.get(w, v.unk_id) for w in s] + [v.eos_id] for s in test]
    flat = np.concatenate(lm.sentence_log10_probs(ids))
    wids = [t for x in ids for t in x]
    assert [batch[i, t] for i, t in enumerate(wids)] == step
    assert flat.tolist() == step
    res = perplexity(lm, test)
    assert res.oovs == (0 if unk else 1)
    assert res.logprob == pytest.approx(sum(x for x in step if np.isfinite(x)), abs=1e-9)


@pytest.mark.parametrize("smoothing,interpolate", [("wb", False), ("wb", True), ("kn", True), ("ukn", False)])
def test_backoff_distributions_sum_to_one(smoothing, interpolate):
    sents, _ = read_text(shared_path("reference", "srilm", "corpora", "shapepose.txt"))
    lm = estimate(sents, order=3, smoothing=smoothing, interpolate=interpolate)
    v = lm.vocab
    states = [lm.initial_state(), (), lm.advance(lm.initial_state(), v.id(sents[0][0]))]
    st_ = lm.initial_state()
    for w in sents[3]:
        st_ = lm.advance(st_, v.id(w))
        states.append(st_)
    rows = lm.logprobs(states)
    assert rows.shape == (len(states), len(v))
    np.testing.assert_allclose((10.0 ** rows).sum(axis=1), 1.0, atol=2e-5)
    assert np.all(rows[:, v.bos_id] == -np.inf)
    assert np.all(rows[:, v.unk_id] == -np.inf)  # closed vocabulary


def test_perplexity_goes_through_the_shared_function_and_matches_sequence_scores():
    lm = estimate(TINY, order=3, smoothing="wb")
    res = perplexity(lm, [["a", "b", "c", "c"]])
    assert res.logprob == pytest.approx(sequence_log10_prob(lm, ["a", "b", "c", "c"]), abs=1e-12)
    assert res.srilm_summary("t").endswith("logprob= -2.314394 ppl= 2.903212 ppl1= 3.789645")


def test_open_vocabulary_gives_unk_the_leftover_unigram_mass_and_scores_oovs():
    closed = estimate(TINY, order=2, smoothing="wb")
    lm = estimate(TINY, order=2, smoothing="wb", unk=True)
    v = lm.vocab
    unk_lp = lm.logprobs([()])[0, v.unk_id]
    assert np.isfinite(unk_lp)
    res = perplexity(lm, [["a", "zzz", "b"]])
    assert (res.oovs, res.words) == (0, 3)
    res_closed = perplexity(closed, [["a", "zzz", "b"]])
    assert (res_closed.oovs, res_closed.words) == (1, 3)
    # all of <unk>'s mass is what the seen words left over
    row = 10.0 ** lm.logprobs([()])[0]
    assert row.sum() == pytest.approx(1.0, abs=1e-6)


def test_fixed_vocabulary_maps_training_oovs_to_unk_and_spreads_mass_over_unseen_words():
    lm = estimate(TINY + [["a", "x"]], order=2, smoothing="wb", vocab=["a", "b", "c", "d"])
    v = lm.vocab
    assert "x" not in v and "d" in v
    row = lm.logprobs([()])[0]
    assert np.isfinite(row[v.id("d")])  # the zeroton gets the leftover mass
    # with a closed vocabulary, the context containing <unk> ("x" -> <unk>) is skipped
    ids, _, _ = lm.ngrams(2)
    assert v.unk_id not in ids[:, 0]


def test_per_order_smoothing_equals_srilm_per_order_flags(tmp_path):
    text = tmp_path / "t.txt"
    text.write_text("\n".join(" ".join(s) for s in TINY) + "\n")
    out = tmp_path / "cli.arpa"
    rc, _, _ = run_cli(ngram_count_main, ["-order", "3", "-wbdiscount3", "-interpolate3", "-gt3min", "1",
                                          "-text", str(text), "-lm", str(out)])
    assert rc == 0
    lm = estimate(TINY, order=3, smoothing={3: "wb"}, interpolate={3: True}, cutoffs={3: 1})
    lm.write_arpa(tmp_path / "api.arpa")
    assert (tmp_path / "api.arpa").read_bytes() == out.read_bytes()
    assert [d.method for d in lm.discounts] == ["gt", "gt", "wb"]


def test_write_counts_lists_raw_counts_sorted(tmp_path):
    text = tmp_path / "t.txt"
    text.write_text("a b\nb a b\n")
    rc, _, _ = run_cli(ngram_count_main, ["-order", "2", "-text", str(text), "-write", str(tmp_path / "c")])
    assert rc == 0
    lines = (tmp_path / "c").read_text().splitlines()
    assert lines[:4] == ["</s>\t2", "<s>\t2", "<s> a\t1", "<s> b\t1"]
    assert "a b\t2" in lines and "b\t3" in lines


# ------------------------------------------------------------------ ARPA I/O
def test_write_arpa_is_deterministic_and_atomic(tmp_path):
    sents, _ = read_text(shared_path("reference", "srilm", "corpora", "shapepose.txt"))
    a = estimate(sents, order=4, smoothing="kn")
    b = estimate(list(sents), order=4, smoothing="kn")
    a.write_arpa(tmp_path / "a.arpa")
    b.write_arpa(tmp_path / "b.arpa")
    assert (tmp_path / "a.arpa").read_bytes() == (tmp_path / "b.arpa").read_bytes()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.arpa", "b.arpa"]  # no temp files left


def test_srilm_arpa_round_trips_byte_for_byte(tmp_path):
    src = shared_path("reference", "srilm", "arpa", "shapepose.o3.kn.default.arpa")
    lm = NgramLM.read_arpa(src)
    lm.write_arpa(tmp_path / "x.arpa")
    assert (tmp_path / "x.arpa").read_bytes() == src.read_bytes()


def test_reading_with_a_lower_order_skips_higher_ngrams_like_ngram_order():
    src = shared_path("reference", "srilm", "arpa", "shapepose.o5.wb.default.arpa")
    lm5 = NgramLM.read_arpa(src)
    lm3 = NgramLM.read_arpa(src, order=3)
    assert (lm5.order, lm3.order) == (5, 3)
    ref3 = NgramLM.read_arpa(src, order=3)
    assert ref3.ngram_counts() == {k: lm5.ngram_counts()[k] for k in (1, 2, 3)}


def test_kenlm_style_files_read_with_zero_for_bos_missing_bows_and_no_unk(tmp_path):
    p = tmp_path / "k.arpa"
    p.write_text("\\data\\\nngram 1=4\nngram 2=2\n\n\\1-grams:\n-1.0\t</s>\n0\t<s>\t-0.5\n"
                 "-0.5\ta\n-0.6989700043\tb\n\n\\2-grams:\n-0.2\t<s> a\n-0.3\ta b\n\n\\end\\\n")
    lm = NgramLM.read_arpa(p)
    v = lm.vocab
    assert not lm.open_vocabulary
    s = lm.initial_state()
    assert lm.logprobs([s])[0, v.id("a")] == pytest.approx(-0.2, abs=1e-7)
    assert lm.logprobs([s])[0, v.id("b")] == pytest.approx(-0.6989700043 - 0.5, abs=1e-6)
    assert lm.logprobs([s])[0, v.bos_id] == -np.inf
    res = perplexity(lm, [["a", "q"]])
    assert res.oovs == 1


ARPA_OK = "\n\\data\\\nngram 1=3\nngram 2=1\n\n\\1-grams:\n-1\t</s>\n-99\t<s>\t-0.1\n-0.5\ta\n\n\\2-grams:\n-0.2\t<s> a\n\n\\end\\\n"


@pytest.mark.parametrize("text,expect", [
    ("", r"missing \\data\\ header"),
    ("hello world\n", r"missing \\data\\ header"),
    (ARPA_OK.replace("ngram 2=1", "ngram 2=5"), r":11: the header declares ngram 2=5 but"),
    (ARPA_OK.replace("-0.5\ta", "-0.x5\ta"), r":9: bad log10 probability '-0.x5'"),
    (ARPA_OK.replace("-0.2\t<s> a", "-0.2\t<s> a b c"), r":12: a 2-gram line needs .* got 5 fields"),
    (ARPA_OK.replace("\\end\\\n", ""), r"missing \\end\\: the file is truncated"),
    (ARPA_OK.replace("\\2-grams:", "\\3-grams:"), r":11: section \\3-grams: but the header declares orders 1..2"),
    (ARPA_OK.replace("-0.5\ta\n", "-0.5\ta\n-0.4\ta\n").replace("ngram 1=3", "ngram 1=4"), r":10: duplicate 1-gram 'a'"),
    (ARPA_OK.replace("-0.1\n", "nan\n"), r":8: bad backoff weight 'nan'"),
])
def test_malformed_arpa_files_raise_arpa_format_error_with_file_and_line(tmp_path, text, expect):
    p = tmp_path / "bad.arpa"
    p.write_text(text)
    with pytest.raises(ArpaFormatError, match=str(p).replace(".", r"\.") + ".*" + expect if expect.startswith(":") else expect):
        NgramLM.read_arpa(p)


def test_binary_and_missing_arpa_files_raise_arpa_format_error(tmp_path):
    p = tmp_path / "bin.arpa"
    p.write_bytes(b"\x00\x01\x02garbage\xff")
    with pytest.raises(ArpaFormatError, match=r"bin.arpa:1: NUL byte"):
        NgramLM.read_arpa(p)
    with pytest.raises(ArpaFormatError, match=r"nope.arpa: no such file"):
        NgramLM.read_arpa(tmp_path / "nope.arpa")


# ------------------------------------------------------------------ estimation errors
@pytest.mark.parametrize("sentences,exc,match", [
    ([], EstimationError, "no training sentences"),
    ([[], []], EstimationError, "no training sentences"),
    ("a b c", ConfigError, "got a string"),
    (["a b", "c"], ConfigError, "sentence 0 is a string"),
])
def test_bad_training_input_raises_specific_errors(sentences, exc, match):
    with pytest.raises(exc, match=match):
        estimate(sentences)


@pytest.mark.parametrize("kwargs,match", [
    ({"order": 0}, "order=0: the n-gram order must be an integer from 1 to 9"),
    ({"order": 10}, "order=10"),
    ({"smoothing": "laplace"}, "smoothing='laplace' \\(order 1\\): expected one of gt, wb, kn, ukn"),
    ({"cutoffs": "some"}, "cutoffs='some'"),
    ({"smoothing": {12: "wb"}}, "order 12 is not an integer from 1 to 9"),
])
def test_bad_settings_raise_config_error(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        estimate(TINY, **kwargs)


def test_zero_modified_kn_count_of_count_fails_like_srilm():
    with pytest.raises(EstimationError, match="one of required modified KneserNey count-of-counts is zero \\(order 1: n1 = 0") as ei:
        estimate(TINY, order=2, smoothing="kn")
    assert ei.value.order == 1
    assert ei.value.log[-1] == "error in discount estimator for order 1"


# ------------------------------------------------------------------ command lines
@pytest.fixture
def tiny_text(tmp_path) -> Path:
    p = tmp_path / "tiny.txt"
    p.write_text("\n".join(" ".join(s) for s in TINY) + "\n")
    return p


def test_ngram_count_failure_exits_1_with_srilm_message_and_no_arpa(tmp_path, tiny_text):
    out = tmp_path / "m.arpa"
    rc, stdout, err = run_cli(ngram_count_main, ["-order", "2", "-kndiscount", "-text", str(tiny_text), "-lm", str(out)])
    assert rc == 1
    assert err == "one of required modified KneserNey count-of-counts is zero\nerror in discount estimator for order 1\n"
    assert not out.exists() and list(tmp_path.iterdir()) == [tiny_text]


@pytest.mark.parametrize("content,match", [
    (None, "no such file"),
    (b"", "no training sentences"),
    (b"\n\n   \n\t\n", "no training sentences"),
    (b"\x7fELF\x00\x00binary", "NUL byte: this looks like a binary file"),
    (b"ok line\n\xff\xfe bad\n", ":2: not UTF-8 text"),
])
def test_ngram_count_bad_text_exits_1_with_a_message(tmp_path, content, match):
    text = tmp_path / "in.txt"
    if content is not None:
        text.write_bytes(content)
    rc, _, err = run_cli(ngram_count_main, ["-text", str(text), "-lm", str(tmp_path / "m.arpa")])
    assert rc == 1
    assert match in err and "Traceback" not in err
    assert not (tmp_path / "m.arpa").exists()


@pytest.mark.parametrize("order", ["0", "10"])
def test_ngram_count_rejects_orders_outside_1_to_9(tiny_text, tmp_path, order):
    rc, _, err = run_cli(ngram_count_main, ["-order", order, "-text", str(tiny_text), "-lm", str(tmp_path / "m.arpa")])
    assert rc == 1 and f"order={order}" in err


@pytest.mark.parametrize("fn,argv,match", [
    (ngram_count_main, ["-text", "x", "-frobnicate"], "unknown option '-frobnicate'"),
    (ngram_count_main, ["-order"], "option -order requires a value"),
    (ngram_count_main, ["-order", "three", "-text", "x"], "'three' is not an integer"),
    (ngram_count_main, ["-lm", "x.arpa"], "no training text"),
    (ngram_main, ["-lm", "x", "-ppl", "y", "-zap"], "unknown option '-zap'"),
    (ngram_main, ["-ppl", "y"], "no model"),
])
def test_usage_errors_print_usage_and_exit_2(fn, argv, match):
    rc, _, err = run_cli(fn, argv)
    assert rc == 2
    assert match in err and "usage:" in err


def test_ngram_ppl_reports_bad_model_files_with_file_and_line(tmp_path, tiny_text):
    bad = tmp_path / "bad.arpa"
    bad.write_text("\\data\\\nngram 1=2\n\n\\1-grams:\n-1\t</s>\n\n\\end\\\n")
    rc, _, err = run_cli(ngram_main, ["-lm", str(bad), "-ppl", str(tiny_text)])
    assert rc == 1 and f"{bad}:4: the header declares ngram 1=2 but the \\1-grams: section has 1 entries" in err
    rc, _, err = run_cli(ngram_main, ["-lm", str(tmp_path / "none.arpa"), "-ppl", str(tiny_text)])
    assert rc == 1 and "no such file" in err


def test_ngram_ppl_debug_levels(tmp_path, tiny_text):
    m = tmp_path / "m.arpa"
    assert run_cli(ngram_count_main, ["-wbdiscount", "-text", str(tiny_text), "-lm", str(m)])[0] == 0
    test = tmp_path / "test.txt"
    test.write_text("a b c c\nb a d\n")
    rc, out, _ = run_cli(ngram_main, ["-lm", str(m), "-ppl", str(test)])
    assert out.splitlines()[0] == f"file {test}: 2 sentences, 7 words, 1 OOVs"
    rc, out, _ = run_cli(ngram_main, ["-lm", str(m), "-ppl", str(test), "-debug", "1"])
    assert out.splitlines()[:2] == ["a b c c", "1 sentences, 4 words, 0 OOVs"]
    rc, out, _ = run_cli(ngram_main, ["-lm", str(m), "-ppl", str(test), "-debug", "2", "-unk"])
    assert "\tp( <unk> | a ...) \t= [OOV] 0 [ -inf ]" in out


def test_ngram_ppl_debug_1_sentence_lines_are_the_perplexity_of_each_sentence_alone(tmp_path, tiny_text):
    m = tmp_path / "m.arpa"
    assert run_cli(ngram_count_main, ["-wbdiscount", "-text", str(tiny_text), "-lm", str(m)])[0] == 0
    test = tmp_path / "test.txt"
    test.write_text("a b c c\nb a d\nd d\nc a b a b\n")
    rc, out, _ = run_cli(ngram_main, ["-lm", str(m), "-ppl", str(test), "-debug", "1"])
    assert rc == 0
    lm = NgramLM.read_arpa(m, order=3)
    sents = [ln.split() for ln in test.read_text().splitlines()]
    per_sentence = "".join(f"{' '.join(s)}\n{perplexity(lm, [s]).srilm_summary('x').split(': ', 1)[1]}\n\n" for s in sents)
    assert out == per_sentence + perplexity(lm, sents).srilm_summary(str(test)) + "\n"


def test_console_scripts_are_installed_and_never_print_a_traceback(tmp_path):
    exe = Path(sys.executable).parent / "motionlm-ngram-count"
    if not exe.exists():
        pytest.skip("console scripts not installed: run `pip install -e . --no-deps`")
    r = subprocess.run([str(exe), "-text", str(tmp_path / "missing.txt"), "-lm", str(tmp_path / "m.arpa")],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 1 and "no such file" in r.stderr and "Traceback" not in r.stderr
    r = subprocess.run([str(exe.parent / "motionlm-ngram"), "-bogus"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "usage:" in r.stderr
