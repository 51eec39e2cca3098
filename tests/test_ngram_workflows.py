"""SRILM's wider workflows in the n-gram engine, item by item (the golden files of
../shared/reference/srilm2 are checked end to end in test_ngram_golden2.py): input handling
(CRLF, BOM, explicit sentence tags, -pau-, separators), the closed-vocabulary Kneser-Ney rule,
counts files (-write/-read), vocabulary files, absolute discounting and additive smoothing, and
the command lines' bounds and refusals."""

from __future__ import annotations

import gzip

import numpy as np
import pytest

from motionlm.errors import ConfigError, CorpusFormatError
from motionlm.lm.ngram import NgramLM, estimate
from motionlm.lm.ngram.cli import ngram_count_main, ngram_main
from motionlm.lm.ngram.counts import (
    PAUSE, count_sentences, read_counts, read_text, read_vocab, split_words, write_counts,
)
from motionlm.lm.ngram.estimation import estimate_counts
from motionlm.lm.scoring import perplexity
from test_ngram import TINY, run_cli


def _write(path, sents, end="\n", prefix=""):
    path.write_bytes((prefix + end.join(" ".join(s) for s in sents) + end).encode("utf-8"))
    return path


# ------------------------------------------------------------------ input handling
def test_crlf_bom_and_explicit_tags_give_the_lf_model_and_the_arpa_reads_back(tmp_path):
    plain = _write(tmp_path / "plain.txt", TINY)
    variants = {
        "crlf": _write(tmp_path / "crlf.txt", TINY, end="\r\n"),
        "bom": _write(tmp_path / "bom.txt", TINY, prefix="\ufeff"),
        "tags": _write(tmp_path / "tags.txt", [["<s>", *s, "</s>"] for s in TINY]),
        "gz": tmp_path / "t.txt.gz",
    }
    variants["gz"].write_bytes(gzip.compress(plain.read_bytes()))
    rc, _, _ = run_cli(ngram_count_main, ["-wbdiscount", "-text", str(plain), "-lm", str(tmp_path / "plain.arpa")])
    assert rc == 0
    want = (tmp_path / "plain.arpa").read_bytes()
    for name, path in variants.items():
        out = tmp_path / f"{name}.arpa"
        rc, _, err = run_cli(ngram_count_main, ["-wbdiscount", "-text", str(path), "-lm", str(out)])
        assert rc == 0, err
        assert out.read_bytes() == want, name
        assert "\r" not in out.read_text() and "\ufeff" not in out.read_text()
        lm = NgramLM.read_arpa(out)  # round-trips: no duplicate 1-gram, no stray word
        assert "\r" not in "".join(lm.vocab.tokens)
    # a CRLF test file scores as the LF one
    test = _write(tmp_path / "test.txt", [["a", "b", "c"], ["c", "a"]])
    test_crlf = _write(tmp_path / "test_crlf.txt", [["a", "b", "c"], ["c", "a"]], end="\r\n")
    outs = [run_cli(ngram_main, ["-lm", str(tmp_path / "plain.arpa"), "-ppl", str(t)])[1] for t in (test, test_crlf)]
    assert outs[0].split("\n", 1)[1] == outs[1].split("\n", 1)[1]


def test_a_bom_counts_only_at_the_start_of_the_file_and_tags_only_at_the_ends(tmp_path):
    p = tmp_path / "t.txt"
    p.write_bytes("\ufeffa b\nc \ufeffd\n<s> x <s> y </s>\n".encode("utf-8"))
    sents, _ = read_text(p)
    assert sents == [["a", "b"], ["c", "\ufeffd"], ["x", "<s>", "y"]]


def test_only_srilm_separators_split_words():
    assert split_words("a\tb\rc  d") == ["a", "b", "c", "d"]
    assert split_words("a\u00a0b c\u3000d") == ["a\u00a0b", "c\u3000d"]  # NBSP and U+3000 stay inside words


def test_pause_is_a_counted_non_event_in_training_and_deleted_in_ppl(tmp_path):
    sents = [["a", PAUSE, "b"], ["b", "a", PAUSE, "a"], ["a", "b"]]
    lm = estimate(sents, order=2, smoothing="wb")
    v = lm.vocab
    ids, lp, _ = lm.ngrams(1)
    uni = {v.token(int(r[0])): p for r, p in zip(ids, lp)}
    assert uni[PAUSE] == -np.inf  # no probability, like <s>
    bi, _, _ = lm.ngrams(2)
    assert any(int(r[0]) == v.id(PAUSE) for r in bi)  # a context ...
    assert not any(int(r[1]) == v.id(PAUSE) for r in bi)  # ... never a prediction
    m = tmp_path / "m.arpa"
    lm.write_arpa(m)
    with_pau = _write(tmp_path / "p.txt", [["a", PAUSE, "b"]])
    without = _write(tmp_path / "q.txt", [["a", "b"]])
    rc, out_p, _ = run_cli(ngram_main, ["-order", "2", "-lm", str(m), "-ppl", str(with_pau), "-debug", "2"])
    rc, out_q, _ = run_cli(ngram_main, ["-order", "2", "-lm", str(m), "-ppl", str(without), "-debug", "2"])
    assert out_p.splitlines()[0] == f"a {PAUSE} b"  # only the echo shows it
    assert out_p.splitlines()[1:-2] == out_q.splitlines()[1:-2]
    assert "2 words, 0 OOVs" in out_p


# ------------------------------------------------------------------ closed vocabulary
def test_closed_vocabulary_kneser_ney_keeps_raw_counts_of_ngrams_starting_with_unk():
    train = [["a", "x", "b", "a"], ["a", "b", "y", "b"], ["b", "a", "b", "x", "a"], ["a", "b", "a"]] * 3
    vocab = ["a", "b"]
    counts = count_sentences(train, 3, vocab)
    from motionlm.lm.ngram.counts import kn_modified_counts

    nonevent = np.zeros(len(counts.vocab), dtype=bool)
    nonevent[[counts.vocab.bos_id, counts.vocab.unk_id]] = True
    mod = kn_modified_counts(counts.tables, 2, nonevent, len(counts.vocab))
    t = counts.tables[2]
    starts_unk = t.parent == counts.vocab.unk_id
    assert starts_unk.any()
    np.testing.assert_array_equal(mod[starts_unk], t.counts[starts_unk])
    lm = estimate(train, order=3, smoothing="wb", vocab=vocab)
    assert "<unk>" not in [lm.vocab.token(int(r[0])) for r in lm.ngrams(1)[0]]  # no <unk> line at all


def test_vocabulary_files_are_read_by_their_first_field(tmp_path):
    p = tmp_path / "v.txt"
    p.write_bytes(b"a\t15\nb 3 extra\n\n  c\r\n")
    assert read_vocab(p) == ["a", "b", "c"]


# ------------------------------------------------------------------ counts files
def test_write_then_read_counts_gives_the_same_model(tmp_path):
    counts = count_sentences(TINY, 3)
    write_counts(counts, tmp_path / "c.txt")
    for smoothing in ("gt", "wb", "cdiscount"):
        a = estimate(TINY, order=3, smoothing=smoothing, cutoffs="none")
        b = estimate_counts(read_counts(tmp_path / "c.txt", 3), smoothing=smoothing, cutoffs="none")
        a.write_arpa(tmp_path / "a.arpa")
        b.write_arpa(tmp_path / "b.arpa")
        assert (tmp_path / "a.arpa").read_bytes() == (tmp_path / "b.arpa").read_bytes(), smoothing
    # -order below the counts' order keeps only the lower orders
    low = estimate_counts(read_counts(tmp_path / "c.txt", 2), smoothing="wb")
    assert low.order == 2
    assert low.ngram_counts() == estimate(TINY, order=2, smoothing="wb").ngram_counts()


def test_read_counts_adds_repeats_and_closes_missing_prefixes(tmp_path):
    p = tmp_path / "c.txt"
    p.write_text("<s>\t2\n</s>\t2\na\t3\nb\t2\n<s> a\t2\na b\t1\na b\t1\nb </s>\t2\na </s>\t1\n")
    c = read_counts(p, 2)
    t2 = c.tables[2]
    ab = t2.keys == c.vocab.id("a") * len(c.vocab) + c.vocab.id("b")
    assert t2.counts[ab].tolist() == [2]


@pytest.mark.parametrize("line,match", [("a b", "count 'b' of 'a'"), ("a\t-1", "count '-1'"), ("a\t1.5", "count '1.5'"),
                                        ("lonely", "expected an n-gram and its count")])
def test_read_counts_rejects_malformed_lines_with_file_and_line(tmp_path, line, match):
    p = tmp_path / "c.txt"
    p.write_text(f"a\t1\n{line}\n")
    with pytest.raises(CorpusFormatError, match=rf"c.txt:2: .*{match}"):
        read_counts(p, 3)


def test_limit_vocab_skips_oov_ngrams_instead_of_mapping_them_to_unk(tmp_path):
    p = tmp_path / "c.txt"
    p.write_text("<s>\t2\n</s>\t2\na\t2\nz\t1\n<s> a\t2\na </s>\t1\na z\t1\nz </s>\t1\n")
    mapped = read_counts(p, 2, vocab_words=["a"])
    limited = read_counts(p, 2, vocab_words=["a"], limit_vocab=True)
    unk = mapped.vocab.unk_id
    assert mapped.tables[1].counts[unk] == 1 and mapped.oovs == 1
    assert limited.tables[1].counts[unk] == 0


def test_ngram_count_read_write_and_write_vocab_on_the_command_line(tmp_path):
    text = _write(tmp_path / "t.txt", TINY)
    c = tmp_path / "c.gz"
    rc, _, _ = run_cli(ngram_count_main, ["-text", str(text), "-write", str(c), "-write-vocab", str(tmp_path / "v.txt")])
    assert rc == 0 and not (tmp_path / "m.arpa").exists()
    assert gzip.decompress(c.read_bytes()).decode().startswith("</s>\t8\n")
    assert (tmp_path / "v.txt").read_text() == "-pau-\n</s>\n<s>\n<unk>\na\nb\nc\n"
    rc, _, _ = run_cli(ngram_count_main, ["-read", str(c), "-wbdiscount", "-lm", str(tmp_path / "r.arpa")])
    rc2, _, _ = run_cli(ngram_count_main, ["-text", str(text), "-wbdiscount", "-lm", str(tmp_path / "t.arpa")])
    assert rc == rc2 == 0
    assert (tmp_path / "r.arpa").read_bytes() == (tmp_path / "t.arpa").read_bytes()


# ------------------------------------------------------------------ absolute discounting, additive smoothing
def test_absolute_discounting_is_kneser_ney_without_count_modification_for_one_constant():
    lm = estimate(TINY, order=2, smoothing="cdiscount", cdiscount=0.5, cutoffs="none")
    row = 10 ** lm.logprobs([lm.initial_state()])[0]
    assert abs(row.sum() - 1) < 1e-5
    v = lm.vocab
    ids, lp, _ = lm.ngrams(2)
    # p(w | <s>) = (c - D) / total for the seen followers of <s>: c(<s> a) = 4 of 8 sentences
    got = {v.token(int(r[1])): 10 ** p for r, p in zip(ids, lp) if int(r[0]) == v.bos_id}
    assert abs(got["a"] - (4 - 0.5) / 8) < 1e-6


def test_additive_smoothing_adds_delta_to_every_count():
    lm = estimate(TINY, order=1, smoothing="addsmooth", addsmooth=1.0)
    v = lm.vocab
    counts = {w: sum(s.count(w) for s in TINY) for w in "abc"}
    total = sum(counts.values()) + len(TINY)  # + </s>
    V = 4  # a b c </s>
    for w, c in counts.items():
        assert abs(10 ** lm.logprobs([()])[0, v.id(w)] - (c + 1) / (total + V)) < 1e-6


@pytest.mark.parametrize("kw,match", [(dict(smoothing="cdiscount", cdiscount=1.5), "in \\[0, 1\\]"),
                                      (dict(smoothing="addsmooth", addsmooth=-1), ">= 0"),
                                      (dict(smoothing="cdiscount", cdiscount=float("nan")), "finite"),
                                      (dict(smoothing="frobnicate"), "expected one of")])
def test_bad_discount_settings_raise_config_errors(kw, match):
    with pytest.raises(ConfigError, match=match):
        estimate(TINY, order=2, **kw)


def test_model_config_runs_the_new_smoothings_through_the_factory():
    from motionlm.lm.factory import fit_scorer

    sents = [list(s) for s in TINY]
    for smoothing, extra in (("cdiscount", {"cdiscount": 0.3}), ("addsmooth", {"addsmooth": 0.1})):
        lm = fit_scorer({"kind": "ngram", "order": 2, "smoothing": smoothing, **extra}, sents)
        direct = estimate(sents, order=2, smoothing=smoothing, **extra)
        assert perplexity(lm, sents).logprob == perplexity(direct, sents).logprob


# ------------------------------------------------------------------ command-line bounds and refusals
@pytest.mark.parametrize("fn,argv,rc,match", [
    (ngram_count_main, ["-order", "99999999999999999999", "-text", "x", "-lm", "y"], 1, "outside 1..9"),
    (ngram_count_main, ["-gt3max", "1e9", "-text", "x"], 2, "'1e9' is not an integer"),
    (ngram_count_main, ["-gt3max", "1000000000", "-text", "x"], 2, "out of range"),
    (ngram_count_main, ["-cdiscount", "2", "-text", "x"], 2, "out of range"),
    (ngram_count_main, ["-prune", "nan", "-text", "x"], 2, "not a finite number"),
    (ngram_count_main, ["-wbdiscount", "-kndiscount", "-text", "x"], 2, "conflicting discounting options"),
    (ngram_count_main, ["-debug", "3", "-text", "x"], 2, "out of range"),
    (ngram_main, ["-lm", "x", "-ppl", "y", "-debug", "3"], 2, "levels 0 (summary), 1 (per sentence) and 2"),
    (ngram_main, ["-lm", "x", "-mix-lm", "y", "-bayes", "2", "-ppl", "z"], 2, "only -bayes 0"),
    (ngram_main, ["-lm", "x", "-mix-lm2", "y", "-ppl", "z"], 2, "need -mix-lm first"),
    (ngram_main, ["-lm", "x"], 2, "nothing to do"),
    (ngram_main, ["-lm", "x", "-mix-lm", "y", "-lambda", "1.5", "-ppl", "z"], 2, "out of range"),
])
def test_numeric_flags_are_bounded_before_use(fn, argv, rc, match):
    got, _, err = run_cli(fn, argv)
    assert got == rc and match in err and "Traceback" not in err


def test_interpolate_with_good_turing_warns_that_it_changes_nothing(tmp_path):
    text = _write(tmp_path / "t.txt", TINY)
    rc, _, err = run_cli(ngram_count_main, ["-interpolate", "-text", str(text), "-lm", str(tmp_path / "a.arpa")])
    assert rc == 0 and "-interpolate has no effect on 1-grams: Good-Turing" in err
    run_cli(ngram_count_main, ["-text", str(text), "-lm", str(tmp_path / "b.arpa")])
    assert (tmp_path / "a.arpa").read_bytes() == (tmp_path / "b.arpa").read_bytes()


def test_lm_dash_writes_the_model_to_stdout_and_nothing_else(tmp_path, monkeypatch):
    text = _write(tmp_path / "t.txt", TINY)
    monkeypatch.chdir(tmp_path)
    rc, out, _ = run_cli(ngram_count_main, ["-text", str(text), "-lm", "-"])
    assert rc == 0 and not (tmp_path / "-").exists()
    run_cli(ngram_count_main, ["-text", str(text), "-lm", "f.arpa"])
    assert out == (tmp_path / "f.arpa").read_text()


def test_text_and_ppl_read_standard_input(tmp_path, monkeypatch):
    import io
    import sys

    text = "\n".join(" ".join(s) for s in TINY) + "\n"
    monkeypatch.setattr(sys, "stdin", io.StringIO(text))
    rc, _, _ = run_cli(ngram_count_main, ["-wbdiscount", "-text", "-", "-lm", str(tmp_path / "a.arpa")])
    assert rc == 0
    run_cli(ngram_count_main, ["-wbdiscount", "-text", str(_write(tmp_path / "t.txt", TINY)), "-lm", str(tmp_path / "b.arpa")])
    assert (tmp_path / "a.arpa").read_bytes() == (tmp_path / "b.arpa").read_bytes()
    monkeypatch.setattr(sys, "stdin", io.StringIO("a b c\n"))
    rc, out, _ = run_cli(ngram_main, ["-lm", str(tmp_path / "a.arpa"), "-ppl", "-"])
    assert rc == 0 and out.startswith("file -: 1 sentences, 3 words, 0 OOVs")
    rc, _, err = run_cli(ngram_main, ["-lm", "-", "-ppl", "-"])
    assert rc == 2 and "can be read only once" in err


def test_compare_labels_name_the_constant_of_absolute_and_additive_smoothing():
    from motionlm.study.compare import _pretty, column_label

    assert column_label("cdiscount", True, "default", 0.3) == "cdiscount(0.3)+int"
    assert _pretty("cdiscount(0.3)+int") == "absolute discounting (D=0.3, interp.)"
    assert _pretty("addsmooth(1)/nocut") == "additive smoothing (δ=1, nocut)"
    assert column_label("wb", False, "default", 0.5) == "wb"


def test_estimate_does_not_double_explicit_sentence_tags():
    tagged = [["<s>", *s, "</s>"] for s in TINY]
    a, b = estimate(TINY, order=3, smoothing="wb"), estimate(tagged, order=3, smoothing="wb")
    assert a.ngram_counts() == b.ngram_counts()
    from motionlm.lm.ngram.arpa import arpa_text

    assert arpa_text(a) == arpa_text(b)
    mid = estimate([["a", "<s>", "b"]] + TINY, order=2, smoothing="wb")  # in mid-sentence an ordinary token
    assert any(int(r[1]) == mid.vocab.bos_id for r in mid.ngrams(2)[0]) is False  # <s> is never predicted


def test_the_pose_corpus_reads_srilm_text_as_the_ngram_tools_do(tmp_path):
    from motionlm.corpus import PoseCorpus

    p = tmp_path / "c.txt"
    p.write_bytes("\ufeffLF_1 LFRF_1\u00a0x\r\n<s> RF_2 LF_1 </s>\n\n".encode("utf-8"))
    corpus = PoseCorpus.from_srilm_text(p)
    assert corpus.token_lists() == read_text(p)[0] == [["LF_1", "LFRF_1\u00a0x"], ["RF_2", "LF_1"]]
    assert [s.meta["line"] for s in corpus.sentences] == [1, 2]
