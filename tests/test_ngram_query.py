"""The n-gram query side: the binary model file (``binary.py``), the ARPA cache, the ARPA reader's
vectorised section parser, and the single-word / candidate-set query paths of ``NgramLM``."""

from __future__ import annotations

import io
import os
from contextlib import redirect_stdout

import numpy as np
import pytest

from motionlm.errors import ArpaFormatError
from motionlm.lm.ngram import NgramLM, estimate
from motionlm.lm.ngram import arpa as arpa_mod
from motionlm.lm.ngram.arpa import arpa_text
from motionlm.lm.ngram.binary import binary_bytes, load_model, read_binary, truncate, write_binary
from motionlm.lm.ngram.cli import ngram_main
from motionlm.lm.scoring import perplexity


def _sentences(n: int, vocab: int, seed: int) -> list[list[str]]:
    rng = np.random.default_rng(seed)
    return [[f"w{int(x)}" for x in rng.zipf(1.3, size=int(rng.integers(2, 12))) % vocab] for _ in range(n)]


@pytest.fixture(scope="module")
def models(tmp_path_factory):
    """A 4-gram WB model of a small Zipfian text, its ARPA file, its binary file, a held-out text."""
    d = tmp_path_factory.mktemp("query")
    lm = estimate(_sentences(600, 60, 0), order=4, smoothing="wb", cutoffs="none")
    arpa = d / "lm.arpa"
    lm.write_arpa(arpa)
    bin_path = d / "lm.bin"
    read = NgramLM.read_arpa(arpa, order=4)
    write_binary(read, bin_path)
    return read, arpa, bin_path, _sentences(80, 70, 1)


def test_binary_model_scores_exactly_as_the_arpa_model(models):
    lm, _, bin_path, test = models
    b = read_binary(bin_path)
    assert b.order == lm.order and b.vocab == lm.vocab and b.open_vocabulary == lm.open_vocabulary
    assert perplexity(b, test) == perplexity(lm, test)
    states = [lm.initial_state(), lm.advance(lm.initial_state(), lm.vocab.id("w1")), ()]
    assert np.array_equal(b.logprobs(states), lm.logprobs(states))
    assert arpa_text(b) == arpa_text(lm)
    assert b.file_counts == lm.file_counts
    assert not b.tables[2].logp.flags.writeable  # mapped read-only


def test_equal_models_give_equal_binary_bytes(models):
    lm, arpa, _, _ = models
    assert binary_bytes(lm) == binary_bytes(NgramLM.read_arpa(arpa, order=4))


def test_binary_read_at_a_lower_order_equals_the_arpa_read_at_that_order(models):
    lm, arpa, bin_path, test = models
    for order in (1, 2, 3):
        low = load_model(bin_path, order)
        ref = NgramLM.read_arpa(arpa, order=order)
        assert low.order == order
        assert perplexity(low, test) == perplexity(ref, test)
        assert arpa_text(low) == arpa_text(ref)
    assert truncate(lm, 9) is lm


@pytest.mark.parametrize("damage, msg", [
    (lambda b: b[:100], "truncated|too short|runs past"),
    (lambda b: b[:len(b) // 2], "runs past the end"),
    (lambda b: b"XXXXXXXX" + b[8:], "no binary model file magic"),
    (lambda b: b[:8] + b"\x07" + b[9:], "format version 7"),
    (lambda b: b[:24] + b"{{" + b[26:], "unreadable header"),
])
def test_damaged_binary_files_raise_arpa_format_error_naming_the_file(models, tmp_path, damage, msg):
    """(load_model takes a file without the magic bytes for ARPA text and its reader refuses it.)"""
    data = models[2].read_bytes()
    p = tmp_path / "bad.bin"
    p.write_bytes(damage(data))
    with pytest.raises(ArpaFormatError, match=msg) as e:
        read_binary(p)
    assert str(p) in str(e.value)


def test_arpa_cache_is_written_once_and_follows_the_arpa_file(models, tmp_path):
    lm, arpa, _, test = models
    src = tmp_path / "m.arpa"
    src.write_bytes(arpa.read_bytes())
    cache = tmp_path / "cache"
    first = load_model(src, 4, cache_dir=cache)
    entries = sorted(cache.iterdir())
    assert len(entries) == 1
    again = load_model(src, 4, cache_dir=cache)
    assert again.tables[1].logp.flags.writeable is False  # mapped from the cache entry
    assert perplexity(again, test) == perplexity(first, test) == perplexity(lm, test)
    # a changed ARPA file gets its own entry: never the old model
    other = estimate(_sentences(300, 40, 5), order=4, smoothing="wb")
    other.write_arpa(src)
    changed = load_model(src, 4, cache_dir=cache)
    assert arpa_text(changed) == arpa_text(NgramLM.read_arpa(src, order=4))
    assert len(list(cache.iterdir())) == 2
    # a damaged entry is rebuilt, not trusted
    for e in cache.iterdir():
        e.write_bytes(e.read_bytes()[:200])
    assert arpa_text(load_model(src, 4, cache_dir=cache)) == arpa_text(changed)


def _run(argv) -> tuple[int, str]:
    buf = io.StringIO()
    with redirect_stdout(buf):
        rc = ngram_main([str(a) for a in argv])
    return rc, buf.getvalue()


def test_cli_reads_binary_and_arpa_models_alike(models, tmp_path):
    _, arpa, _, test = models
    text = tmp_path / "test.txt"
    text.write_text("\n".join(" ".join(s) for s in test) + "\n")
    out_bin = tmp_path / "w.bin"
    assert _run(["-order", 4, "-lm", arpa, "-write-bin", out_bin])[0] == 0
    rc_a, ppl_a = _run(["-order", 4, "-lm", arpa, "-ppl", text, "-debug", 2])
    rc_b, ppl_b = _run(["-order", 4, "-lm", out_bin, "-ppl", text, "-debug", 2])
    rc_c, ppl_c = _run(["-order", 4, "-lm", arpa, "-bin-cache", tmp_path / "c", "-ppl", text, "-debug", 2])
    rc_d, ppl_d = _run(["-order", 4, "-lm", arpa, "-bin-cache", tmp_path / "c", "-ppl", text, "-debug", 2])
    assert rc_a == rc_b == rc_c == rc_d == 0
    assert ppl_a == ppl_b == ppl_c == ppl_d
    assert _run(["-lm", out_bin, "-ppl", text])[1] == _run(["-lm", arpa, "-ppl", text])[1]  # default -order 3


def test_cli_refuses_write_bin_to_stdout(models):
    assert ngram_main(["-lm", str(models[1]), "-write-bin", "-"]) == 2


def test_logprob_and_candidate_logprobs_equal_the_full_rows(models):
    lm, _, _, test = models
    V = lm.vocab
    states = []
    for s in test[:30]:
        st = lm.initial_state()
        for w in s:
            states.append(st)
            st = lm.advance(st, V.get(w, V.unk_id))
    states = list(dict.fromkeys(states)) + [(), (V.id("w3"), V.id("w1"))]
    rng = np.random.default_rng(3)
    fresh = NgramLM.read_arpa(models[1], order=4)  # no cached rows
    full = lm.logprobs(states)
    for i, st in enumerate(states):
        cands = np.concatenate([rng.integers(0, len(V), 12), [V.bos_id, V.eos_id, V.unk_id]])
        assert np.array_equal(fresh.logprobs([st], candidates=cands)[0], full[i, cands])
        assert [fresh.logprob(st, int(c)) for c in cands] == full[i, cands].tolist()
    assert np.array_equal(fresh.logprobs(states, candidates=np.arange(len(V))), full)
    assert lm.logprobs(states, candidates=[]).shape == (len(states), 0)
    with pytest.raises(IndexError):
        lm.logprob((), len(V))


ARPA_MIXED = """\\data\\
ngram 1=5
ngram 2=3

\\1-grams:
-0.6\t</s>
-99\t<s>\t-0.3
-0.5\ta\t-0.2

-0.7\tb
-0.8  c   -0.1\r

\\2-grams:
-0.2\t<s> a
-0.3 a b
-0.1\tb\t</s>

\\end\\
"""


def test_vectorised_section_parser_equals_the_line_parser(tmp_path, monkeypatch):
    """Blank lines inside a section, lines with and without a bow, spaces, tabs and CRs: the fast
    section parser gives what the per-line parser gives."""
    p = tmp_path / "m.arpa"
    p.write_text(ARPA_MIXED)
    fast = arpa_mod.read_ngrams(p)
    monkeypatch.setattr(arpa_mod, "_fast_section", lambda *a: None)
    slow = arpa_mod.read_ngrams(p)
    assert fast.vocab == slow.vocab and fast.counts == slow.counts and fast.unk_has_prob == slow.unk_has_prob
    for k in (1, 2):
        for x, y in zip(fast.explicit[k], slow.explicit[k]):
            assert (x is None and y is None) or np.array_equal(x, y, equal_nan=True)


def test_a_word_only_a_longer_ngram_has_joins_the_vocabulary(tmp_path):
    p = tmp_path / "m.arpa"
    p.write_text("\\data\\\nngram 1=2\nngram 2=1\n\n\\1-grams:\n-0.5\t<s>\t-0.1\n-0.3\t</s>\n\n"
                 "\\2-grams:\n-0.2\t<s> zz\n\n\\end\\\n")
    a = arpa_mod.read_ngrams(p)
    assert "zz" in a.vocab
    assert a.vocab.token(int(a.explicit[2][0][0, 1])) == "zz"


def test_help_answers_without_numpy():
    import subprocess
    import sys

    code = ("import sys; from motionlm.lm.ngram.cli import ngram_main; rc = ngram_main(['-help']); "
            "print('numpy' in sys.modules, rc)")
    env = dict(os.environ)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True).stdout
    assert out.split() == ["False", "0"]


@pytest.mark.parametrize("unk", [False, True])
def test_compiled_kernels_equal_the_row_path_bit_for_bit_on_tables_not_closed_under_suffixes(unk):
    """The C kernels (whole texts, one word, candidate sets) against ``logprobs`` rows, on a KN
    model whose cutoffs leave n-grams without their suffix rows, with OOVs in the text."""
    lm = estimate(_sentences(800, 300, 4), order=4, smoothing="kn", interpolate=True, unk=unk)
    assert any((lm.tables[k].suffix < 0).any() for k in range(2, 5))  # the case the kernels must not assume away
    V = lm.vocab
    test = _sentences(60, 400, 5)  # with OOVs
    states, step, ids = [], [], []
    for s in test:
        st, x = lm.initial_state(), [V.get(w, V.unk_id) for w in s] + [V.eos_id]
        for t in x:
            states.append(st)
            step.append(lm.logprobs([st])[0, t])
            st = lm.advance(st, t)
        ids.append(x)
    step = np.array(step)
    flat = np.concatenate(lm.sentence_log10_probs(ids))
    assert np.array_equal(flat.view(np.int64), step.view(np.int64))  # sign bits too
    wids = [t for x in ids for t in x]
    assert np.array_equal(np.array([lm.logprob(s, t) for s, t in zip(states, wids)]).view(np.int64), step.view(np.int64))
    uniq = list(dict.fromkeys(states)) + [(V.unk_id,), (V.bos_id, V.unk_id, V.eos_id)]
    lm._lp_cache.clear()  # noqa: SLF001 - the kernel, not sliced cached rows
    cand = lm.logprobs(uniq, candidates=np.arange(len(V)))
    assert np.array_equal(cand, lm.logprobs(uniq))
    res = perplexity(lm, test)
    assert res.oovs == sum(w not in V for s in test for w in s) * (not unk)


def test_compiled_kernels_refuse_ids_outside_the_vocabulary_and_survive_pickling(models):
    import pickle

    lm = models[0]
    V = len(lm.vocab)
    with pytest.raises(IndexError, match="outside the vocabulary"):
        lm.flat_log10_probs(np.array([1, V]), np.array([2]))
    with pytest.raises(IndexError, match="outside the vocabulary"):
        lm.logprob((V + 3,), 1)
    with pytest.raises(IndexError):
        lm.logprobs([(V,)], candidates=[1])
    with pytest.raises(TypeError):
        lm.logprob((1,), "w1")
    st = lm.initial_state()
    again = pickle.loads(pickle.dumps(lm))
    assert again.logprob(st, 2) == lm.logprob(st, 2) == lm.logprobs([st])[0, 2]
