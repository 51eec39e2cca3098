"""The low-memory paths of ``motionlm-ngram-count`` give the results of the straightforward ones:
per-sentence ends and suffix-carrying sort keys in counting, estimation and backoff weights one
span of contexts at a time, count tables handed over to estimation, the ARPA file written piece by
piece, and a start-up that imports nothing the count path does not use."""

from __future__ import annotations

import gzip
import subprocess
import sys

import numpy as np
import pytest

from motionlm import _io
from motionlm.errors import ConfigError, EstimationError
from motionlm.lm import _kernels as kernels
from motionlm.lm.ngram import arpa, estimate
from motionlm.lm.ngram import counts as counts_mod
from motionlm.lm.ngram import estimation as estimation_mod
from motionlm.lm.ngram import model as model_mod
from motionlm.lm.ngram.counts import count_sentences
from motionlm.lm.ngram.estimation import estimate_counts
from motionlm.lm.ngram.model import context_spans
from motionlm.lm.ngram.prune import prune

_RNG = np.random.default_rng(11)
_WORDS = [f"w{i}" for i in range(30)] + ["é", "日本", "-pau-"]
CORPUS = [[_WORDS[min(int(j), len(_WORDS) - 1)] for j in _RNG.zipf(1.3, size=n)] for n in _RNG.integers(1, 12, size=300)]
_SMALL = [f"w{i}" for i in range(6)]
_rng = np.random.default_rng(5)
TINY = [[_SMALL[int(j) % 6] for j in _rng.zipf(1.5, size=n)] for n in _rng.integers(1, 6, size=40)]  # retries, BOW warnings


def _padded(corpus, per_sentence):
    voc = count_sentences(corpus, 1).vocab
    ids = np.array([voc.id(w) for s in corpus for w in s], dtype=np.int64)
    lengths = np.array([len(s) for s in corpus])
    seq, ends, _ = counts_mod.pad_sentences(ids, lengths, voc, per_sentence=per_sentence)
    return voc, seq, ends


def _assert_tables_equal(want, got):
    assert len(want) == len(got)
    for a, b in zip(want, got):
        for f in ("keys", "counts", "suffix"):
            np.testing.assert_array_equal(getattr(a, f), getattr(b, f))


# ------------------------------------------------------------------ counting
@pytest.mark.parametrize("packed", [True, False])
def test_per_sentence_ends_count_what_per_position_ends_count(monkeypatch, packed):
    if not packed:
        monkeypatch.setattr(counts_mod, "_PACKED_BITS", 0)
    voc, seq, sent_end = _padded(CORPUS, per_sentence=False)
    _, seq2, ends = _padded(CORPUS, per_sentence=True)
    np.testing.assert_array_equal(seq, seq2)
    assert len(ends) == len(CORPUS) and ends[-1] == len(seq)
    np.testing.assert_array_equal(np.repeat(ends, np.diff(ends, prepend=0)), sent_end)
    for order in (1, 2, 3, 5):
        want = counts_mod.count_ngrams(seq, sent_end, order, len(voc))
        held = [seq.copy(), ends.copy()]
        got = counts_mod.count_ngrams(held, None, order, len(voc), per_sentence=True)
        assert held == []
        _assert_tables_equal(want, got)


@pytest.mark.parametrize("order", [2, 3])
def test_a_vocabulary_bigger_than_the_text_counts_in_both_forms(order):
    # the last order's keys carry their suffix rows in the low bits: at order 2 a unigram row, a
    # word id, which can need more bits than a position of a short text (the counts are exact
    # either way; hypothesis found ['w0', 'w1'] with a 5-word vocabulary failing before)
    voc = count_sentences([[f"v{i}" for i in range(40)]], 1).vocab
    ids = np.array([voc.id("v7"), voc.id("v39")], dtype=np.int64)
    seq, sent_end, _ = counts_mod.pad_sentences(ids, np.array([2]), voc)
    want = counts_mod.count_ngrams(seq, sent_end, order, len(voc))
    _, ends, _ = counts_mod.pad_sentences(ids, np.array([2]), voc, per_sentence=True)
    got = counts_mod.count_ngrams([seq.copy(), ends], None, order, len(voc), per_sentence=True)
    _assert_tables_equal(want, got)
    assert int(got[order].counts.sum()) == 4 - order + 1  # <s> v7 v39 </s>
    np.testing.assert_array_equal(got[2].suffix, got[2].keys % len(voc))  # a bigram's suffix row: its last word


def test_ngram_keys_per_sentence_and_suffix_low_against_the_position_form():
    """The kernel's two options against its default form: per-sentence ends give the same keys;
    suffix_low keys (the suffix row in the low bits), sorted and read by ngram_rows without the
    previous rows, give the position form's keys, counts and suffixes."""
    voc, seq, sent_end = _padded(CORPUS, per_sentence=False)
    _, _, ends = _padded(CORPUS, per_sentence=True)
    B, n = len(voc), len(seq)
    pbits = (n - 1).bit_length()
    row_prev = seq
    for k in (2, 3, 4):
        by_pos = np.frombuffer(kernels.ngram_keys(seq, sent_end, row_prev, k, B, pbits), dtype=np.uint64)
        assert bytes(kernels.ngram_keys(seq, ends, row_prev, k, B, pbits, True)) == by_pos.tobytes()
        srt = np.sort(by_pos)
        row = np.empty(n, dtype=np.int32)
        want = [bytes(a) for a in kernels.ngram_rows(srt, pbits, None, row_prev, row)]
        low = np.sort(np.frombuffer(kernels.ngram_keys(seq, ends, row_prev, k, B, pbits, True, True), dtype=np.uint64))
        assert [bytes(a) for a in kernels.ngram_rows(low, pbits, None, None, None)] == want
        row_prev = row


def test_ngram_keys_and_rows_refuse_inconsistent_options():
    seq = np.array([0, 1, 2, 1, 0, 2, 1], dtype=np.int32)
    with pytest.raises(ValueError, match="per_sentence"):  # the last end must be the stream's length
        kernels.ngram_keys(seq, np.array([3, 6], np.int64), seq, 2, 3, 3, True)
    with pytest.raises(ValueError, match="ascend"):
        kernels.ngram_keys(seq, np.array([5, 3, 7], np.int64), seq, 2, 3, 3, True)
    with pytest.raises(ValueError, match="suffix_low"):  # no bits for the suffix
        kernels.ngram_keys(seq, np.array([7], np.int64), seq, 2, 3, 0, True, True)
    with pytest.raises(ValueError, match="suffix row"):  # a row that does not fit in pbits bits
        kernels.ngram_keys(seq, np.array([7], np.int64), np.full(7, 9, np.int32), 2, 3, 2, True, True)
    srt = np.array([1 << 3, 2 << 3], dtype=np.uint64)
    with pytest.raises(ValueError, match="row_prev None"):
        kernels.ngram_rows(srt, 3, None, None, np.empty(2, np.int32))


def test_count_text_of_an_empty_text_per_sentence(tmp_path):
    p = tmp_path / "empty.txt"
    p.write_text("\n\n")
    c, stats = counts_mod.count_text(p, 3)
    assert stats.sentences == 0 and all(len(t) == (1 if t.order == 0 else len(c.vocab) if t.order == 1 else 0) for t in c.tables)


# ------------------------------------------------------------------ spans
@pytest.mark.parametrize("max_rows", [1, 2, 3, 7, 50, 10_000])
def test_context_spans_cover_every_row_and_context_in_whole_contexts(max_rows):
    c = count_sentences(CORPUS, 3)
    B = len(c.vocab)
    for k in (1, 2, 3):
        keys, n_ctx = c.tables[k].keys, len(c.tables[k - 1])
        spans = context_spans(keys, B, n_ctx, max_rows)
        assert spans[0][0] == 0 and spans[0][2] == 0 and spans[-1][1] == len(keys) and spans[-1][3] == n_ctx
        for (r0, r1, c0, c1), nxt in zip(spans, spans[1:] + [None]):
            ctx = keys[r0:r1] // B if k > 1 else np.zeros(r1 - r0, np.int64)
            assert np.all((ctx >= c0) & (ctx < c1))  # the span's rows are its contexts' ...
            if nxt is not None:
                assert (r1, c1) == (nxt[0], nxt[2]) and r1 > r0  # ... contiguous, in order
                biggest = int(np.bincount(ctx - c0).max()) if r1 > r0 else 0
                assert r1 - r0 <= max_rows + biggest  # at most max_rows rows besides its biggest context
        if k > 1 and len(keys) > max_rows:
            assert len(spans) > 1


_METHODS = [("gt", False), ("gt", True), ("wb", False), ("wb", True), ("kn", False), ("kn", True), ("ukn", True)]


@pytest.mark.parametrize("corpus,vocab", [(CORPUS, None), (TINY, _SMALL[:5])], ids=["corpus", "tiny-with-oovs"])
@pytest.mark.parametrize("method,interp", _METHODS)
@pytest.mark.parametrize("unk", [False, True])
def test_estimation_by_spans_is_the_whole_order_estimation(monkeypatch, corpus, vocab, method, interp, unk):
    """Spans of 1 and 3 rows give the ARPA bytes and the -debug 1 log of one span per order (the
    default, at this size), for every method, closed and open vocabulary, with OOVs, retries and
    BOW warnings; pruning (recomputeBOWs by spans too) as well."""
    smoothing = {k: method for k in (2, 3)}  # unigrams: Good-Turing (KN needs more data there)

    def run():
        log: list[str] = []
        try:
            lm = estimate(corpus, order=3, smoothing=smoothing, interpolate=interp, cutoffs={3: 1}, unk=unk, vocab=vocab, log=log)
        except EstimationError as e:  # too little data for the method: the same failure either way
            return str(e), log
        return arpa.arpa_bytes(lm), log, arpa.arpa_bytes(prune(lm, 1e-3))

    want = run()
    if corpus is TINY and method == "gt":
        assert any("mass left" in ln for ln in want[1]) and any("BOW" in ln for ln in want[1])
    for rows in (1, 3):
        monkeypatch.setattr(model_mod, "SPAN_ROWS", rows)
        monkeypatch.setattr(estimation_mod, "SPAN_ROWS", rows)
        assert run() == want


@pytest.mark.parametrize("smoothing", ["wb", "gt", "cdiscount"])
def test_orders_with_no_ngrams_below_the_top_one(smoothing):
    # a one-word sentence at order 5: the 3-, 4- and 5-gram tables are empty (an empty order below
    # the top one once raised UnboundLocalError where its contexts holding <unk> are marked)
    lm = estimate([["a"]], order=5, smoothing=smoothing)
    text = arpa.arpa_bytes(lm).decode()
    assert "ngram 2=2\nngram 3=0\nngram 4=0\nngram 5=0\n" in text
    assert text == arpa._arpa_text_lines(lm)


# ------------------------------------------------------------------ handing the counts over
def test_estimate_counts_takes_a_list_it_empties_and_leaves_plain_counts_alone():
    c = count_sentences(CORPUS, 3)
    before = [(t.keys.copy(), t.counts.copy(), t.suffix.copy()) for t in c.tables]
    kn = {2: "kn", 3: "kn"}
    want = arpa.arpa_bytes(estimate_counts(c, smoothing=kn))
    for t, (keys, cnt, sfx) in zip(c.tables, before):  # estimation never changes the caller's counts
        np.testing.assert_array_equal(t.keys, keys)
        np.testing.assert_array_equal(t.counts, cnt)
        np.testing.assert_array_equal(t.suffix, sfx)
    held = [count_sentences(CORPUS, 3)]
    assert arpa.arpa_bytes(estimate_counts(held, smoothing=kn)) == want
    assert held == []
    with pytest.raises(ConfigError, match="NgramCounts or a list holding one"):
        estimate_counts([c, c])


# ------------------------------------------------------------------ writing piece by piece
def test_write_output_of_pieces_is_the_write_of_their_join(tmp_path, capsysbinary):
    pieces = [b"\n\\data\\\n", b"ngram 1=2\n", b"", "é".encode()]
    _io.write_output(tmp_path / "a.arpa", iter(pieces))
    assert (tmp_path / "a.arpa").read_bytes() == b"".join(pieces)
    _io.write_output(tmp_path / "a.arpa.gz", iter(pieces))
    assert (tmp_path / "a.arpa.gz").read_bytes() == _io.gzip_bytes(b"".join(pieces))
    assert gzip.decompress((tmp_path / "a.arpa.gz").read_bytes()) == b"".join(pieces)
    _io.write_output("-", iter(pieces))
    assert capsysbinary.readouterr().out == b"".join(pieces)
    for one in (bytearray(b"xy"), memoryview(b"xy"), np.frombuffer(b"xy", np.uint8)):  # any bytes-like: one piece
        _io.write_output(tmp_path / "b.txt", one)
        assert (tmp_path / "b.txt").read_bytes() == b"xy"


def test_a_failing_piece_leaves_the_old_file_and_no_temp(tmp_path):
    target = tmp_path / "m.arpa"
    target.write_bytes(b"old")

    def pieces():
        yield b"new part"
        raise MemoryError("out of memory half way")

    with pytest.raises(MemoryError):
        _io.write_output(target, pieces())
    assert target.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.arpa"]


def test_arpa_pieces_join_to_the_line_writer(monkeypatch):
    lm = estimate(CORPUS, order=3, smoothing="wb", cutoffs="none")
    monkeypatch.setattr(arpa, "ARPA_PIECE_LINES", 5)  # many pieces per section
    pieces = list(arpa.arpa_pieces(lm))
    assert len(pieces) > 3 * 2 + 2
    assert b"".join(pieces) == arpa._arpa_text_lines(lm).encode("utf-8")  # noqa: SLF001


# ------------------------------------------------------------------ start-up
def test_the_count_path_imports_no_module_it_does_not_use(tmp_path):
    """Every module costs resident memory from the start (hashlib: OpenSSL's libcrypto, 3.6 MB),
    and the count path's peak starts from there."""
    text = tmp_path / "t.txt"
    text.write_text("a b c\nb c a\n")
    code = ("import sys; from motionlm.lm.ngram.cli import ngram_count_main\n"
            f"rc = ngram_count_main(['-order', '3', '-wbdiscount', '-text', {str(text)!r}, '-lm', {str(tmp_path / 'm.arpa')!r}])\n"
            "print(rc, sorted(m for m in ('hashlib', '_hashlib', 'secrets', 'random', 'subprocess') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split("\n")[-2]
    assert out == "0 []"
    assert (tmp_path / "m.arpa").read_text().startswith("\n\\data\\\n")
