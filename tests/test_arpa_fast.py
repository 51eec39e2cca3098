"""The C ARPA parser (``_kernels.parse_arpa``, read_ngrams' fast path) against the Python reader:
array by array, bit for bit, on estimated models and hand-written files; where the C parser refuses
a file, the Python reader's result or error is what read_ngrams gives."""

from __future__ import annotations

import re

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from motionlm.errors import ArpaFormatError
from motionlm.lm.ngram import arpa, estimate
from motionlm.lm.ngram.counts import MAX_ORDER

_WORDS = [f"w{i}" for i in range(40)] + ["\u00e9t\u00e9", "\u00fc"]
_RNG = np.random.default_rng(7)
SENTS = [[_WORDS[min(int(i), len(_WORDS) - 1)] for i in _RNG.zipf(1.6, size=int(n))] for n in _RNG.integers(3, 12, 300)]


def _python(text: str, order=None, name="m.arpa"):
    use_n, sections = arpa._parse(text, name, order)
    return arpa._build(sections, use_n, name)


def _same(fast: arpa.ArpaNgrams, slow: arpa.ArpaNgrams) -> None:
    assert fast.vocab.tokens == slow.vocab.tokens
    assert (fast.order, fast.unk_has_prob, fast.counts) == (slow.order, slow.unk_has_prob, slow.counts)
    assert sorted(fast.explicit) == sorted(slow.explicit)
    for k, (ids, lp, bw) in slow.explicit.items():
        fids, flp, fbw = fast.explicit[k]
        assert fids.dtype == ids.dtype == np.int64 and fids.shape == ids.shape and (fids == ids).all()
        assert flp.dtype == lp.dtype == np.float32 and flp.view(np.uint32).tolist() == lp.view(np.uint32).tolist()
        if bw is None:
            assert fbw is None
        else:
            assert fbw.dtype == np.float32
            assert fbw.view(np.uint32).tolist() == bw.view(np.uint32).tolist()  # NaN included


def _check(text: str, order=None, *, fast_expected=True) -> None:
    """The C parse equals the Python parse (or, refused, read_ngrams still gives the Python result)."""
    fast = arpa._read_fast(text, order)
    slow = _python(text, order)
    if fast_expected:
        assert fast is not None
    if fast is not None:
        _same(fast, slow)


@pytest.mark.parametrize("smoothing", ["wb", "kn", "gt"])
@pytest.mark.parametrize("order", [1, 2, 3, 5])
@pytest.mark.parametrize("unk", [False, True])
def test_estimated_models_parse_identically(smoothing, order, unk):
    lm = estimate(SENTS, order=order, smoothing=smoothing, unk=unk, cutoffs="none" if order > 1 else "default")
    text = arpa.arpa_text(lm)
    for read_order in sorted({None, 1, max(1, order - 1), order}, key=str):
        _check(text, read_order)
    _check(text.replace("\n", "\r\n"))  # CRLF
    _check(re.sub(r"\n", " \t\n", text))  # trailing whitespace
    _check(text.replace("\t", "   "))  # spaces for tabs


KENLM_STYLE = """\\data\\
ngram 1=4
ngram 2=2
ngram 3=1

\\1-grams:
-1.5\t<unk>\t0
0\t<s>\t-0.5
-0.25\t</s>
-.75\ta\t+0.25

\\2-grams:
-0.5\t<s> a\t-1e-05
-inf\ta </s>

\\3-grams:
-0.125\t<s> a </s>

\\end\\
"""


@pytest.mark.parametrize("text", [
    KENLM_STYLE,  # <unk> with a probability, 0 for <s>, no backoffs at the top, -inf, +, leading '.'
    "junk before\n\n\\data\\\n ngram  1 = 2 \nngram\t2=0\n\n\\1-grams:\n-1 a\n-2 b -99\n\\end\\\nafter the end\n",
    "\\data\\\nngram 1=2\n\\1-grams:\n\n-1 a\n\n\n-2.5e+01 b\n\n\\end\\",  # blank lines inside, no final newline
    "\\data\\\nngram 1=3\n\\1-grams:\n-1 \u00e9t\u00e9\n-2 \u00a0x\n-3 y\x0bz\n\\end\\\n",  # non-ASCII, other spaces in words
    "\\data\\\nngram 01=1\n\\01-grams:\n-1e-400 a\n\\end\\\n",  # an underflow to 0, leading zeros
    "\\data\\\nngram 1=2\n\\1-grams:\n-3.4028235e38 a 3.4028234e38\n-99.5 b -1e2\n\\end\\\n",  # float32 extremes, below -99
    "\\data\\\nngram 1=2\nngram 2=1\n\\1-grams:\n-1 a\n-2 b\n\\2-grams:\n-0.1 a b 0.5\n\\end\\\n",  # top-order backoff
])
def test_hand_written_files_parse_identically(text):
    for order in (None, 1, 2):
        _check(text, order)


@pytest.mark.parametrize("text", [
    # legal, but left to the Python reader: a word no unigram has, a section before \1-grams:
    "\\data\\\nngram 1=1\nngram 2=1\n\\1-grams:\n-1 a\n\\2-grams:\n-1 a b\n\\end\\\n",
    "\\data\\\nngram 1=2\nngram 2=1\n\\2-grams:\n-1 a b\n\\1-grams:\n-1 a\n-1 b\n\\end\\\n",
])
def test_legal_files_the_c_parser_leaves_to_python_read_the_same(text, tmp_path):
    assert arpa._read_fast(text, None) is None
    p = tmp_path / "m.arpa"
    p.write_text(text)
    ref = _python(text)
    _same(arpa.read_ngrams(p), ref)


BAD = [
    "\\data\\\nngram 1=3\n\\1-grams:\n-1 a\n-2 b\n\\end\\\n",  # header count too high
    "\\data\\\nngram 1=1\n\\1-grams:\n-1 a\n-2 b\n\\end\\\n",  # too low
    "\\data\\\nngram 1=1000000000000\n\\1-grams:\n-1 a\n\\end\\\n",  # absurd
    "\\data\\\nngram 1=2\n\\1-grams:\n-1 a\n-2 a\n\\end\\\n",  # duplicate unigram
    "\\data\\\nngram 1=2\nngram 2=2\n\\1-grams:\n-1 a\n-2 b\n\\2-grams:\n-1 a b\n-1 a b\n\\end\\\n",  # duplicate bigram
    "\\data\\\nngram 1=1\n\\1-grams:\n-1 a\n",  # no \end\
    "\\data\\\nngram 1=1\n\\1-grams:\n-1 a x y\n\\end\\\n",  # fields
    "\\data\\\nngram 1=1\n\\1-grams:\nnan a\n\\end\\\n",
    "\\data\\\nngram 1=1\n\\1-grams:\n0.5 a\n\\end\\\n",  # positive
    "\\data\\\nngram 1=1\n\\1-grams:\n-1e39 a\n\\end\\\n",  # outside float32
    "\\data\\\nngram 1=1\n\\1-grams:\n-1 a -inf\n\\end\\\n",  # -inf backoff
    "\\data\\\nngram 1=1\n\\1-grams:\n-1_0 a\n\\end\\\n",
    "\\data\\\nngram 1=1\n\\1-grams:\n-1 a\n\\2-grams:\n\\end\\\n",  # undeclared section
    "\\data\\\nngram 1=1\nngram 3=1\n\\1-grams:\n-1 a\n\\end\\\n",  # orders not contiguous
    "\\data\\\nngram 1=1\njunk\n\\1-grams:\n-1 a\n\\end\\\n",  # an n-gram line before any section
    "\\data\\\nngram 1=1\n\\1-grams:\n-1 a\n\\1-grams:\n-1 a\n\\end\\\n",  # a section twice
    "ngram 1=1\n\\1-grams:\n-1 a\n\\end\\\n",  # no \data\
]


@pytest.mark.parametrize("text", BAD)
def test_bad_files_are_refused_and_raise_the_python_readers_error(text, tmp_path):
    assert arpa._read_fast(text, None) is None
    p = tmp_path / "m.arpa"
    p.write_text(text)
    with pytest.raises(ArpaFormatError) as slow:
        _python(text, name=str(p))
    with pytest.raises(ArpaFormatError) as got:
        arpa.read_ngrams(p)
    assert str(got.value) == str(slow.value)


_BASE = arpa.arpa_text(estimate(SENTS, order=3, smoothing="wb", cutoffs="none"))
_NOISE = list(" \t\r\n\\-+.0123456789eEinfa\x0b\u00a0") + ["-99", "-inf", "nan", "\\end\\", "ngram", "-grams:", "1e999"]


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(st.integers(0, len(_BASE)), st.integers(0, 3), st.sampled_from(_NOISE)), min_size=1, max_size=4),
       st.sampled_from([None, 1, 2, 3]))
def test_mutated_files_fast_path_agrees_with_python_or_defers(edits, order):
    """Whatever the C parser accepts, the Python reader accepts with the same arrays."""
    text = _BASE
    for at, cut, ins in edits:
        at = min(at, len(text))
        text = text[:at] + ins + text[at + cut:]
    fast = arpa._read_fast(text, order)
    if fast is None:
        return
    _same(fast, _python(text, order))


def test_max_order_is_the_readers():
    assert MAX_ORDER <= 16  # the C parser's MAX_ORDER


def test_numbers_are_pythons_float_bit_for_bit():
    """Every spelling of the fast path (<= 15 digits, exponents to 22) and of the slow one (more
    digits, larger exponents, subnormals, the float32 edge) gives float()'s value, then float32's."""
    rng = np.random.default_rng(3)
    toks = []
    for _ in range(3000):
        digits = "".join(rng.choice(list("0123456789"), size=int(rng.integers(1, 20))))
        point = int(rng.integers(0, len(digits) + 1))
        mant = digits[:point] + "." + digits[point:] if rng.random() < 0.8 else digits
        if mant == ".":
            mant = "0."
        exp = f"{'eE'[int(rng.integers(2))]}{rng.choice(['', '+', '-'])}{int(rng.integers(0, 45)):0{int(rng.integers(1, 4))}d}" \
            if rng.random() < 0.5 else ""
        toks.append("-" + mant + exp)
    toks += ["-1e-45", "-1.4e-45", "-7e-46", "-3.4028235e38", "-3.4028235677973e38", "-2.2250738585072014e-308", "-0", "+0", "-.5",
             "-5.", "-0000000000000000000001.5", "-1.00000000000000000000001", "-9007199254740993", "-123456789012345e-22",
             "-123456789012345e22", "-1234567890123456e-22", "-0.1e-9999"]
    with np.errstate(over="ignore"):
        toks = [t for t in toks if np.isfinite(np.float32(float(t)))]  # the rest are errors (outside float32)
    assert len(toks) > 2000
    lines = "".join(f"{t}\tw{i}\t{t[1:] if i % 2 else t}\n" for i, t in enumerate(toks))
    text = f"\\data\\\nngram 1={len(toks)}\nngram 2=0\n\n\\1-grams:\n{lines}\n\\2-grams:\n\n\\end\\\n"
    fast = arpa._read_fast(text, None)
    assert fast is not None
    _same(fast, _python(text))
    lp = fast.explicit[1][1][np.argsort(fast.explicit[1][0][:, 0])]
    want = [np.float32(float(t)) if float(t) > -99 else np.float32(-np.inf) for _, t in sorted(
        (fast.vocab.tokens.index(f"w{i}"), t) for i, t in enumerate(toks))]
    assert lp.view(np.uint32).tolist() == np.array(want, np.float32).view(np.uint32).tolist()
