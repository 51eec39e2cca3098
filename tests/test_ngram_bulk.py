"""The bulk paths of ``motionlm-ngram-count``: the vectorised ARPA writer (byte-identical to the
line-by-line one) and ``-text`` read straight into id arrays (the same counts as read_text +
count_sentences, for every way a line can be written)."""

from __future__ import annotations

import numpy as np
import pytest

from motionlm.lm.ngram import estimate
from motionlm.lm.ngram import arpa, counts as counts_mod
from motionlm.lm.ngram.counts import count_sentences, count_text, read_text

_RNG = np.random.default_rng(3)
_WORDS = [f"w{i}" for i in range(30)] + ["é", "ü", "日本", "語", "-pau-"]
CORPUS = [[_WORDS[min(int(j), len(_WORDS) - 1)] for j in _RNG.zipf(1.3, size=n)] for n in _RNG.integers(1, 12, size=300)]


@pytest.mark.parametrize("smoothing,order", [("wb", 3), ("kn", 3), ("gt", 2), ("ukn", 4)])
def test_vectorised_writer_is_the_line_writer(smoothing, order):
    methods = {k: smoothing for k in range(2, order + 1)}  # unigrams: Good-Turing (KN needs more data there)
    lm = estimate(CORPUS, order=order, smoothing=methods, interpolate=smoothing != "gt", cutoffs="none")
    assert arpa.arpa_bytes(lm) == arpa._arpa_text_lines(lm).encode("utf-8")  # noqa: SLF001
    assert arpa.arpa_text(lm) == arpa._arpa_text_lines(lm)  # noqa: SLF001


def test_writer_keeps_signed_zero_and_log0():
    lm = estimate(CORPUS, order=2, smoothing="wb", cutoffs="none")
    t1 = lm.tables[1]
    t1.bow[np.flatnonzero(t1.node)[:2]] = np.float32(-0.0)  # "%.7g" writes -0 and 0 apart
    t1.logp[np.flatnonzero(t1.has)[-1]] = np.float32(-120.0)  # log 0: -99
    got = arpa.arpa_text(lm)
    assert got == arpa._arpa_text_lines(lm)  # noqa: SLF001
    assert "\t-0\n" in got and "-99\t" in got


def test_writer_with_a_nul_in_a_word():
    lm = estimate([["a\x00b", "c"], ["c", "a\x00b"]], order=2, smoothing="wb", cutoffs="none")
    assert "a\x00b c" in arpa.arpa_text(lm)
    assert arpa.arpa_text(lm) == arpa._arpa_text_lines(lm)  # noqa: SLF001


TRICKY = ("\ufeffa b c\r\n\n  \t \n<s> a b </s>\n<s>\n</s>\n<s> </s>\n</s> a <s>\na </s> b\n<s> <s> a\na b </s> </s>\n"
          "x\ty\tz\n-pau- a\nlast line")


@pytest.mark.parametrize("vocab", [None, ["a", "b", "x"]])
@pytest.mark.parametrize("text", [TRICKY, TRICKY + "\n", "a\x0bb\x0cc\u3000d e\u2028f\n\x85g h\xa0\n", "one"])
def test_count_text_equals_read_text_then_count(tmp_path, vocab, text):
    p = tmp_path / "t.txt"
    p.write_text(text, encoding="utf-8", newline="")
    sents, n_lines = read_text(p)
    want = count_sentences(sents, 3, vocab)
    got, stats = count_text(p, 3, vocab)
    assert (stats.lines, stats.sentences, stats.words) == (n_lines, len(sents), sum(map(len, sents)))
    assert got.vocab == want.vocab and got.oovs == want.oovs
    for a, b in zip(got.tables, want.tables):
        for f in ("keys", "counts", "suffix"):
            np.testing.assert_array_equal(getattr(a, f), getattr(b, f))


def test_count_text_keeps_unicode_spaces_inside_words(tmp_path):
    p = tmp_path / "nbsp.txt"
    p.write_text("a\xa0b c\nc a\xa0b\n", encoding="utf-8")  # a no-break space is part of a word (SRILM)
    got, stats = count_text(p, 2)
    assert "a\xa0b" in got.vocab and stats.words == 4


def test_count_text_of_empty_text(tmp_path):
    p = tmp_path / "empty.txt"
    p.write_text("\n \n\t\n", encoding="utf-8")
    _, stats = count_text(p, 3)
    assert (stats.lines, stats.sentences, stats.words) == (3, 0, 0)


@pytest.mark.parametrize("k", [1, 2, 3, 6, 7, 9])
def test_packed_sort_order_is_lexsorts(k):
    rng = np.random.default_rng(k)
    rank = rng.permutation(1000)  # 10 bits a word: orders >= 7 take np.lexsort itself
    ids = np.unique(rng.integers(0, 1000, size=(5000, k)), axis=0)
    rng.shuffle(ids)
    want = np.lexsort([rank[ids[:, k - 1]]] + [rank[ids[:, j]] for j in range(k - 1)])
    np.testing.assert_array_equal(arpa._strcmp_order(rank, ids), want)  # noqa: SLF001


def test_counts_without_packing_equal_the_packed_counts(monkeypatch):
    """Where an n-gram's key and position do not fit in one uint64 (huge vocabularies and corpora)
    the keys alone are sorted, carrying their positions: the same count tables."""
    packed = count_sentences(CORPUS, 4)
    monkeypatch.setattr(counts_mod, "_PACKED_BITS", 0)
    unpacked = count_sentences(CORPUS, 4)
    for a, b in zip(packed.tables, unpacked.tables):
        for f in ("keys", "counts", "suffix"):
            np.testing.assert_array_equal(getattr(a, f), getattr(b, f))


def test_count_ngrams_rows_are_sorted_distinct_and_closed():
    """Every order's keys are sorted and distinct, the counts add up to the positions with an
    n-gram of that order, and every suffix row is the row of the n-gram without its oldest word."""
    c = count_sentences(CORPUS, 5)
    B = len(c.vocab)
    for k in range(2, 6):
        t = c.tables[k]
        assert np.all(np.diff(t.keys) > 0)
        assert int(t.counts.sum()) == sum(max(0, len(s) + 3 - k) for s in CORPUS)  # <s> w1 .. wL </s>: L + 3 - k starts
        ids = counts_mod.ngram_ids(c.tables, k, np.arange(len(t)), B)
        sfx = counts_mod.ngram_ids(c.tables, k - 1, t.suffix, B)
        np.testing.assert_array_equal(ids[:, 1:], sfx)


@pytest.mark.parametrize("packed", [True, False])
def test_the_buffer_list_form_counts_the_same_and_lets_go_of_the_buffers(monkeypatch, packed):
    """count_ngrams([seq, sent_end], None, ...) (what count_text passes, so that the arrays can be
    freed before the last order, which keeps no row per position) gives the array form's tables and
    empties the list."""
    if not packed:
        monkeypatch.setattr(counts_mod, "_PACKED_BITS", 0)
    voc = count_sentences(CORPUS, 1).vocab
    ids = np.array([voc.id(w) for s in CORPUS for w in s], dtype=np.int64)
    lengths = np.array([len(s) for s in CORPUS])
    seq, sent_end, _ = counts_mod.pad_sentences(ids, lengths, voc)
    for order in (1, 2, 4):
        want = counts_mod.count_ngrams(seq, sent_end, order, len(voc))
        held = [seq.copy(), sent_end.copy()]
        got = counts_mod.count_ngrams(held, None, order, len(voc))
        assert held == []
        for a, b in zip(want, got):
            for f in ("keys", "counts", "suffix"):
                np.testing.assert_array_equal(getattr(a, f), getattr(b, f))


def test_ngram_rows_without_a_row_buffer_gives_the_same_tables():
    from motionlm.lm import _kernels as kernels

    srt = np.sort(np.array([5 << 3 | 0, 5 << 3 | 2, 7 << 3 | 1, 9 << 3 | 3], dtype=np.uint64))
    prev = np.array([0, 1, 2, 3, 4], dtype=np.int32)
    row = np.empty(5, dtype=np.int32)
    with_row = [bytes(a) for a in kernels.ngram_rows(srt, 3, None, prev, row)]
    assert [bytes(a) for a in kernels.ngram_rows(srt, 3, None, prev, None)] == with_row
    assert row.tolist() == [0, 1, 0, 2, -1]
