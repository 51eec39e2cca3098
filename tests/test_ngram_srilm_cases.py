"""SRILM 1.7.3 behaviours a differential fuzz of motionlm-ngram-count / motionlm-ngram against a
real SRILM found outside the golden files: each test is one mismatch class, fixed. Expected values
are SRILM's formulas (docs/srilm-compat.md of ../shared) on a hand-made corpus, or, where a formula
would be the code under test again, a few numbers of SRILM's own output with the command that
printed them. No test calls SRILM."""

from __future__ import annotations

import math

import numpy as np
import pytest

from motionlm.lm.ngram import NgramLM
from motionlm.lm.ngram.cli import ngram_count_main, ngram_main
from motionlm.lm.ngram.counts import count_sentences, read_counts, read_text, srilm_trie_rows
from test_ngram import run_cli


def _arpa(path) -> dict[str, tuple[float, float | None]]:
    """{n-gram: (log10 p, bow or None)} of an ARPA file."""
    out = {}
    for line in path.read_text().splitlines():
        parts = line.split("\t")
        if len(parts) >= 2 and parts[0] and not parts[0].startswith("\\"):
            out[parts[1]] = (float(parts[0]), float(parts[2]) if len(parts) > 2 else None)
    return out


def _close(a: float, b: float) -> bool:
    return abs(a - b) <= 1e-6 * max(1.0, abs(b))


# ------------------------------------------------------------------ lines of sentence tags only
def test_a_line_of_sentence_tags_only_is_an_empty_sentence_in_training(tmp_path):
    # SRILM's countSentence takes every non-empty line: '<s>', '</s>' and '<s> </s>' are <s> </s>
    p = tmp_path / "t.txt"
    p.write_text("a b\n<s> </s>\n</s>\n\n<s>\nb a\n")
    assert read_text(p)[0] == [["a", "b"], [], [], [], ["b", "a"]]
    rc, _, err = run_cli(ngram_count_main, ["-text", str(p), "-order", "2", "-write", str(tmp_path / "c.txt"),
                                            "-wbdiscount", "-lm", str(tmp_path / "m.arpa"), "-debug", "1"])
    assert rc == 0, err
    assert "5 sentences, 4 words" in err
    counts = dict(line.split("\t") for line in (tmp_path / "c.txt").read_text().splitlines())
    assert counts["<s> </s>"] == "3" and counts["<s>"] == "5" and counts["</s>"] == "5"
    # the token-list path counts the same
    c = count_sentences(read_text(p)[0], 2)
    assert int(c.tables[0].counts[0]) == 4 + 5 * 2
    # Witten-Bell, context <s>: followers a 1, b 1, </s> 3 (total 5, 3 types): p = c / (5 + 3);
    # they cover the whole vocabulary (a, b, </s>), so the BOW denominator is 0 and SRILM rescales
    # them to sum to 1: p(</s> | <s>) = (3/8) / (5/8)
    m = _arpa(tmp_path / "m.arpa")
    assert _close(m["<s> </s>"][0], math.log10(3 / 5))
    assert _close(m["<s> a"][0], math.log10(1 / 5))


def test_tag_only_lines_are_scored_and_echoed_as_written_and_undefined_ppl1_printed(tmp_path):
    p = tmp_path / "t.txt"
    p.write_text("a b\nb a\n")
    rc, _, err = run_cli(ngram_count_main, ["-text", str(p), "-order", "2", "-wbdiscount", "-lm", str(tmp_path / "m.arpa")])
    assert rc == 0, err
    test = tmp_path / "q.txt"
    test.write_text("<s> a b </s>\n<s> </s>\n</s>\n<s> <s>\n")
    rc, out, err = run_cli(ngram_main, ["-lm", str(tmp_path / "m.arpa"), "-order", "2", "-ppl", str(test), "-debug", "2"])
    assert rc == 0, err
    blocks = out.split("\n\n")
    # SRILM echoes the line's words as written (tags too), then scores <s> </s>
    assert blocks[0].splitlines()[0] == "<s> a b </s>"
    assert blocks[1].splitlines()[0] == "<s> </s>"
    assert blocks[1].splitlines()[2] == "1 sentences, 0 words, 0 OOVs"
    p_eos = 10 ** _arpa(tmp_path / "m.arpa")["</s>"][0]  # P(</s> | <s>) backs off: bow(<s>) + p(</s>)
    lp = _arpa(tmp_path / "m.arpa")["<s>"][1] + math.log10(p_eos)
    assert blocks[1].splitlines()[3] == f"0 zeroprobs, logprob= {lp:.7g} ppl= {10 ** -lp:.7g} ppl1= undefined"
    assert blocks[2].splitlines()[0] == "</s>"
    # '<s> <s>': the inner <s> is a word of probability 0 (a zeroprob): no word scored, ppl1 undefined
    assert blocks[3].splitlines()[0] == "<s> <s>"
    assert blocks[3].splitlines()[-1].startswith("1 zeroprobs,") and blocks[3].endswith("ppl1= undefined")
    assert out.splitlines()[-2] == f"file {test}: 4 sentences, 3 words, 0 OOVs"


def test_an_empty_ppl_file_prints_only_the_first_summary_line(tmp_path):
    p = tmp_path / "t.txt"
    p.write_text("a b\n")
    run_cli(ngram_count_main, ["-text", str(p), "-lm", str(tmp_path / "m.arpa")])
    empty = tmp_path / "e.txt"
    empty.write_text("\n \n")
    rc, out, _ = run_cli(ngram_main, ["-lm", str(tmp_path / "m.arpa"), "-ppl", str(empty)])
    assert rc == 0
    assert out == f"file {empty}: 0 sentences, 0 words, 0 OOVs\n"  # TextStats prints no ppl of nothing


# ------------------------------------------------------------------ <unk> in a model read without -unk
# a bigram model that gives <unk> a probability (and a bigram ending in it)
_OPEN = "\n".join(["\\data\\", "ngram 1=5", "ngram 2=2", "", "\\1-grams:", "-0.69897\t</s>", "-99\t<s>\t-0.30103",
                   "-0.39794\ta\t-0.1", "-0.69897\t<unk>\t-0.2", "-1\tz", "", "\\2-grams:", "-0.30103\t<s> a",
                   "-0.5\ta <unk>", "", "\\end\\", ""])


def test_a_model_that_gives_unk_a_probability_scores_oovs_without_the_unk_flag(tmp_path):
    # SRILM's ngram maps an OOV to <unk> and scores it whenever the model gives <unk> a probability;
    # -unk changes nothing then (it warns "non-zero probability for <unk> in closed-vocabulary LM")
    lm = tmp_path / "m.arpa"
    lm.write_text(_OPEN)
    test = tmp_path / "q.txt"
    test.write_text("a qqq a\n")
    outs = [run_cli(ngram_main, ["-lm", str(lm), "-order", "2", "-ppl", str(test), "-debug", "2", *u])[1] for u in ([], ["-unk"])]
    assert outs[0] == outs[1]
    lines = outs[0].splitlines()
    assert lines[2] == "\tp( <unk> | a ...) \t= [2gram] 0.3162278 [ -0.5 ]"
    # a after <unk>: no bigram "<unk> a": bow(<unk>) + p(a)
    assert lines[3] == f"\tp( a | <unk> ...) \t= [1gram] {10 ** (-0.2 - 0.39794):.7g} [ {-0.2 - 0.39794:.7g} ]"
    assert "3 words, 0 OOVs" in outs[0]


def test_a_minus_99_unk_unigram_is_found_by_the_lookup_but_counts_as_an_oov(tmp_path):
    # SRILM's wordProbBO finds the -99 unigram ([1gram]); a zero probability of <unk> is an OOV
    lm = tmp_path / "m.arpa"
    lm.write_text(_OPEN.replace("-0.69897\t<unk>\t-0.2", "-99\t<unk>\t-0.2").replace("-0.5\ta <unk>\n", "")
                  .replace("ngram 2=2", "ngram 2=1"))
    test = tmp_path / "q.txt"
    test.write_text("qqq a\n")
    for u in ([], ["-unk"]):
        rc, out, err = run_cli(ngram_main, ["-lm", str(lm), "-order", "2", "-ppl", str(test), "-debug", "2", *u])
        assert rc == 0, err
        assert out.splitlines()[1] == "\tp( <unk> | <s> ) \t= [1gram] 0 [ -inf ]", u
        assert "2 words, 1 OOVs" in out


# ------------------------------------------------------------------ -bayes 0 over different vocabularies
def test_a_word_a_component_lacks_leaves_no_unk_node_in_its_history(tmp_path):
    # SRILM reads every model into one shared vocabulary: under B the history word 'x' (only A's)
    # is a word without a context node, so B's lookup of y after it is B's unigram, not "<unk> y"
    a = tmp_path / "a.arpa"
    a.write_text("\\data\\\nngram 1=4\n\n\\1-grams:\n-0.5\t</s>\n-99\t<s>\n-0.5\tx\n-0.5\ty\n\n\\end\\\n")
    b = tmp_path / "b.arpa"
    b.write_text("\\data\\\nngram 1=4\nngram 2=1\n\n\\1-grams:\n-0.5\t</s>\n-99\t<s>\n-0.6\t<unk>\t-0.4\n"
                 "-0.7\ty\n\n\\2-grams:\n-0.1\t<unk> y\n\n\\end\\\n")
    test = tmp_path / "q.txt"
    test.write_text("x y\n")
    rc, out, err = run_cli(ngram_main, ["-lm", str(a), "-mix-lm", str(b), "-lambda", "0.5", "-bayes", "0", "-unk",
                                        "-order", "2", "-ppl", str(test), "-debug", "2"])
    assert rc == 0, err
    line = out.splitlines()[2]
    p = 0.5 * 10 ** -0.5 + 0.5 * 10 ** -0.7  # A: p(y), B: p(y), no backoff weight of a missing node
    assert line == f"\tp( y | x ...) \t= [1gram][1gram] {10 ** float(np.float32(math.log10(p))):.7g} [ {float(np.float32(math.log10(p))):.7g} ]"


# ------------------------------------------------------------------ zero counts of SRILM's count trie (-read)
def test_kneser_ney_counts_of_zero_are_observed_followers(tmp_path):
    # -limit-vocab drops every n-gram with w1, so no bigram ends in </s> any more: its KN count is 0.
    # SRILM still counts </s> as an observed follower of the empty context and gives it the
    # interpolated share: D = n1 / (n1 + 2 n2) = 1/3 (w3: 1, w0: 2), total 3, 3 followers
    # (w0, w3, </s>), lambda = D * 3 / 3, V = 3:
    # ngram-count -read c.counts -order 3 -ukndiscount -interpolate -vocab v.txt -limit-vocab -lm -
    c = tmp_path / "c.counts"
    c.write_text("<s>\t2\n<s> w0\t2\n<s> w0 w0\t2\nw0\t4\nw0 w0\t2\nw0 w0 w1\t1\nw0 w0 w3\t1\nw0 w1\t1\n"
                 "w0 w1 </s>\t1\nw0 w3\t1\nw0 w3 w1\t1\nw1\t2\nw1 </s>\t2\n</s>\t2\nw3\t1\nw3 w1\t1\nw3 w1 </s>\t1\n")
    v = tmp_path / "v.txt"
    v.write_text("w0\nw3\n")
    rc, _, err = run_cli(ngram_count_main, ["-read", str(c), "-order", "3", "-ukndiscount", "-interpolate", "-vocab", str(v),
                                            "-limit-vocab", "-lm", str(tmp_path / "m.arpa")])
    assert rc == 0, err
    m = _arpa(tmp_path / "m.arpa")
    D, lam, V = 1 / 3, 1 / 3, 3
    assert _close(m["</s>"][0], math.log10(lam / V))
    assert _close(m["w0"][0], math.log10((2 - D) / 3 + lam / V))
    assert _close(m["w3"][0], math.log10((1 - D) / 3 + lam / V))


def test_a_zero_count_prefix_is_observed_and_the_start_unigram_always_made(tmp_path):
    # 'w0 w9 w3' alone makes the trie nodes 'w0' and 'w0 w9' (count 0): SRILM's Witten-Bell counts
    # w9 as a follower of w0 (2 types, total 2): p(x | w0) = 2 / (2 + 2)
    c = tmp_path / "c.counts"
    c.write_text("w0\t3\nx\t2\nw0 x\t2\nw0 w9 w3\t1\n")
    rc, _, err = run_cli(ngram_count_main, ["-read", str(c), "-order", "3", "-wbdiscount", "-lm", str(tmp_path / "m.arpa"),
                                            "-write", str(tmp_path / "w.counts")])
    assert rc == 0, err
    m = _arpa(tmp_path / "m.arpa")
    assert _close(m["w0 x"][0], math.log10(2 / 4))
    assert m["<s>"][0] == -99
    # -write dumps the trie as SRILM does: the prefixes the file lacked, with count 0
    assert set((tmp_path / "w.counts").read_text().splitlines()) == {"w0\t3", "x\t2", "w0 x\t2", "w0 w9\t0", "w0 w9 w3\t1"}


def test_unigrams_of_total_zero_get_the_whole_mass_spread(tmp_path):
    # only <s> (a non-event) has a unigram count: SRILM skips a context of total 0, then spreads the
    # mass 1 over the 3 words without a probability; p(w9 | w0) = 1 / (1 + 1) (Witten-Bell):
    # ngram-count -read c.counts -order 2 -wbdiscount2 -gt1min 1 -lm -  prints w0's bow -0.1249387
    c = tmp_path / "c.counts"
    c.write_text("<s>\t14\nw0 w9\t1\n")
    rc, _, err = run_cli(ngram_count_main, ["-read", str(c), "-order", "2", "-wbdiscount2", "-gt1min", "1",
                                            "-lm", str(tmp_path / "m.arpa")])
    assert rc == 0, err
    m = _arpa(tmp_path / "m.arpa")
    for w in ("</s>", "w0", "w9"):
        assert _close(m[w][0], math.log10(1 / 3)), w
    assert _close(m["w0 w9"][0], math.log10(1 / 2))
    assert _close(m["w0"][1], math.log10((1 - 1 / 2) / (1 - 1 / 3)))
    assert _close(m["w0"][1], -0.1249387)


def test_srilm_trie_rows_are_the_counted_ngrams_and_their_prefixes(tmp_path):
    c = tmp_path / "c.counts"
    c.write_text("a b c\t1\nb\t2\n")
    counts = read_counts(c, 3)
    trie = srilm_trie_rows(counts.tables, 3, len(counts.vocab))
    voc = counts.vocab
    assert trie[3] is None  # the one trigram
    # order 2: 'a b' (a prefix) but not 'b c' (a suffix our tables add to be closed under suffixes)
    t2 = counts.tables[2]
    rows = {(voc.token(int(k) // len(voc)), voc.token(int(k) % len(voc))): bool(m) for k, m in zip(t2.keys, trie[2])}
    assert rows == {("a", "b"): True, ("b", "c"): False}
    assert {voc.token(i) for i in np.flatnonzero(trie[1])} == {"a", "b"}


@pytest.mark.parametrize("flags", [["-wbdiscount"], ["-ukndiscount1", "-interpolate1", "-gt1min", "2"]])
def test_a_non_event_known_only_as_a_prefix_gets_its_minus_99_unigram(tmp_path, flags):
    # every vocabulary word is counted or a prefix: -pau- (a prefix) still gets '-99 -pau-'
    c = tmp_path / "c.counts"
    c.write_text("-pau- b\t1\nb\t2\n<s>\t1\n</s>\t1\n<unk>\t1\n<s> b\t1\nb </s>\t1\n")
    rc, _, err = run_cli(ngram_count_main, ["-read", str(c), "-order", "2", *flags, "-lm", str(tmp_path / "m.arpa")])
    assert rc == 0, err
    m = _arpa(tmp_path / "m.arpa")
    assert m["-pau-"][0] == -99
    assert NgramLM.read_arpa(tmp_path / "m.arpa").ngram_counts()[1] == 4


def test_a_line_of_count_zero_is_a_trie_node_and_written_back(tmp_path):
    # 'w0 </s>\t0' is a follower of w0 for SRILM (Witten-Bell: total 1, 2 types): p(w9 | w0) = 1 / 3;
    # ngram-count -read c.counts -order 2 -wbdiscount2 -gt1min 1 -lm -  prints -0.4771213 w0 w9
    c = tmp_path / "c.counts"
    c.write_text("<s>\t14\nw0 </s>\t0\nw0 w9\t1\n")
    rc, _, err = run_cli(ngram_count_main, ["-read", str(c), "-order", "2", "-wbdiscount2", "-gt1min", "1",
                                            "-lm", str(tmp_path / "m.arpa"), "-write", str(tmp_path / "w.counts")])
    assert rc == 0, err
    assert _close(_arpa(tmp_path / "m.arpa")["w0 w9"][0], math.log10(1 / 3))
    assert set((tmp_path / "w.counts").read_text().splitlines()) == {"<s>\t14", "w0\t0", "w0 </s>\t0", "w0 w9\t1"}
    counts = read_counts(c, 2)
    assert counts.zero_rows is not None and int(counts.zero_rows[2].sum()) == 1


def test_counts_without_unigram_lines_estimate_with_the_mass_spread(tmp_path):
    # no unigram has a count: the unigram context (total 0) is skipped and its mass 1 spread over
    # a, b, </s>; Witten-Bell bigrams: p(b | a) = 2 / (2 + 1), p(a | b) = 1 / (1 + 1)
    c = tmp_path / "c.counts"
    c.write_text("a b\t2\nb a\t1\n")
    rc, _, err = run_cli(ngram_count_main, ["-read", str(c), "-order", "2", "-wbdiscount", "-lm", str(tmp_path / "m.arpa")])
    assert rc == 0, err
    m = _arpa(tmp_path / "m.arpa")
    assert all(_close(m[w][0], math.log10(1 / 3)) for w in ("a", "b", "</s>"))
    assert _close(m["a b"][0], math.log10(2 / 3)) and _close(m["b a"][0], math.log10(1 / 2))
    assert _close(m["a"][1], math.log10((1 - 2 / 3) / (1 - 1 / 3)))
