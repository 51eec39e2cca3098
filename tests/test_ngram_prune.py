"""SRILM's relative-entropy pruning (``-prune``, ``-minprune``): motionlm.lm.ngram.prune.prune.

1. The E group of ../shared/reference/srilm2/ through the Python API: ``ngram-count -kndiscount
   -prune 1e-5|1e-4`` (pruning the estimated model in memory) and ``ngram -lm X -prune 1e-5
   -write-lm`` (pruning a model read from its ARPA file), each compared with SRILM's ARPA file
   (n-gram sets, header counts, values within 1e-6) and the ``-ppl`` summary of the model read
   back, as ``ngram`` reads it.
2. A literal, loop-by-loop re-implementation of SRILM's trie algorithm (pruneProbs, computeBOW,
   contextProb, recomputeBOWs, distributeProb) on dicts, against the vectorised one, on settings
   the goldens do not cover (order 4, other discountings, -minprune 3, the -pau- non-event).
3. Properties: threshold 0 changes nothing, a huge threshold leaves what min_order protects, the
   pruned model is normalised, more threshold prunes a superset, bad arguments raise ConfigError.
"""

from __future__ import annotations

import math
import re
import time

import numpy as np
import pytest

from conftest import shared_path
from motionlm.errors import ConfigError
from motionlm.lm.ngram import NgramLM, estimate
from motionlm.lm.ngram.counts import read_text
from motionlm.lm.ngram.prune import prune
from motionlm.lm.scoring import perplexity
from test_ngram_golden import parse_arpa_entries

F32 = np.float32
EPS = 3e-6
LN10 = math.log(10.0)


def _ref(*parts: str):
    return shared_path("reference", "srilm2", *parts)


def _sents(name: str):
    return read_text(_ref("corpora", name))[0]


def _header(text: str) -> dict[int, int]:
    return {int(m.group(1)): int(m.group(2)) for m in re.finditer(r"^ngram (\d+)=(\d+)$", text, re.M)}


def assert_same_arpa(ours: str, theirs: str, what: str, tol: float = 1e-6) -> None:
    assert _header(ours) == _header(theirs), what
    a, b = parse_arpa_entries(ours), parse_arpa_entries(theirs)
    assert set(a) == set(b), (what, sorted(set(a) ^ set(b))[:10])
    for g, (p, bw) in b.items():
        q, c = a[g]
        assert abs(p - q) <= tol * max(1.0, abs(p)), (what, g, p, q)
        assert (bw is None) == (c is None), (what, g, bw, c)
        if bw is not None:
            assert abs(bw - c) <= tol * max(1.0, abs(bw)), (what, g, bw, c)


def _ppl_summary(lm: NgramLM, tmp_path, corpus: str) -> str:
    """Write, read back with order 3 (as ``ngram -order 3 -lm``) and score the test text."""
    path = tmp_path / "scored.arpa"
    lm.write_arpa(path)
    back = NgramLM.read_arpa(path, order=3)
    return perplexity(back, _sents(f"{corpus}.test")).srilm_summary(f"{corpus}.test")


def _golden_summary(name: str) -> str:
    return _ref(name).read_text().strip("\n")


# ==================================================================== 1. SRILM's goldens
CORPORA = ["sp", pytest.param("doc", marks=pytest.mark.slow)]


@pytest.mark.parametrize("corpus", CORPORA)
@pytest.mark.parametrize("name,threshold", [("prune5", 1e-5), ("prune4", 1e-4)])
def test_ngram_count_prune_reproduces_srilm(corpus, name, threshold, tmp_path):
    # ngram-count -order 3 -kndiscount -prune T -text C.train -lm out/lm.arpa; ngram -ppl C.test
    lm = estimate(_sents(f"{corpus}.train"), order=3, smoothing="kn", interpolate=False)
    log: list[str] = []
    pruned = prune(lm, threshold, log=log)
    assert any(re.fullmatch(r"pruned \d+ 3-grams", ln) for ln in log), log
    out = tmp_path / "lm.arpa"
    pruned.write_arpa(out)
    golden = _ref(f"{corpus}.E.{name}.lm.arpa").read_text()
    assert_same_arpa(out.read_text(), golden, f"{corpus}.E.{name}")
    assert pruned.ngram_counts() == _header(golden)
    assert sum(pruned.ngram_counts().values()) < sum(lm.ngram_counts().values())
    assert _ppl_summary(pruned, tmp_path, corpus) == _golden_summary(f"{corpus}.E.{name}.2.out")


@pytest.mark.parametrize("corpus", CORPORA)
def test_ngram_prune_of_a_loaded_model_reproduces_srilm(corpus, tmp_path):
    # ngram-count -kndiscount -interpolate; ngram -lm out/lm.arpa -prune 1e-5 -write-lm out/pruned.arpa
    lm = estimate(_sents(f"{corpus}.train"), order=3, smoothing="kn", interpolate=True)
    lm_path = tmp_path / "lm.arpa"
    lm.write_arpa(lm_path)
    assert_same_arpa(lm_path.read_text(), _ref(f"{corpus}.E.ngprune5.lm.arpa").read_text(), f"{corpus} estimate")
    loaded = NgramLM.read_arpa(lm_path, order=3)  # SRILM prunes the model it read: %.7g -> float32
    pruned = prune(loaded, 1e-5)
    out = tmp_path / "pruned.arpa"
    pruned.write_arpa(out)
    golden = _ref(f"{corpus}.E.ngprune5.pruned.arpa").read_text()
    assert_same_arpa(out.read_text(), golden, f"{corpus}.E.ngprune5")
    if corpus == "doc":  # the bows are recomputed from the rounded file values: SRILM's bytes
        assert out.read_text() == golden
    assert _ppl_summary(pruned, tmp_path, corpus) == _golden_summary(f"{corpus}.E.ngprune5.3.out")


@pytest.mark.slow
def test_doc_prune_is_fast_enough():
    # the English text (29k words, 17.6k bigrams): pruning is vectorised, well under a second
    lm = estimate(_sents("doc.train"), order=3, smoothing="kn", interpolate=True)
    t = time.perf_counter()
    prune(lm, 1e-6)
    assert time.perf_counter() - t < 5.0


# ==================================================================== 2. a literal SRILM trie
class _Trie:
    """SRILM's BOnode trie over dicts: a context (oldest word first) -> [bow, {word: logp}];
    every path prefix of a node (its suffixes, most recent word first) is a node too."""

    def __init__(self, entries: dict, order: int, nonevents: set, events: list) -> None:
        self.order = order
        self.nonevents = nonevents
        self.events = events
        self.nodes: dict[tuple, list] = {(): [F32(0), {}]}
        for g, (_lp, bw) in entries.items():
            if bw is not None and len(g) < order:
                for j in range(len(g)):
                    self.nodes.setdefault(g[j:], [F32(0), {}])
                self.nodes[g][0] = F32(-np.inf if bw <= -99 else bw)
        for g, (lp, _bw) in entries.items():
            if len(g) <= order:
                self.nodes[g[:-1]][1][g[-1]] = F32(-np.inf if lp <= -99 else lp)

    @staticmethod
    def p(lp) -> float:
        return 0.0 if lp == -np.inf else math.exp(float(lp) * LN10)

    def word_prob(self, w, ctx: tuple, clen: int) -> F32:
        logp, bow = F32(-np.inf), F32(0)
        if w in self.nodes[()][1]:
            logp = self.nodes[()][1][w]
        for j in range(1, min(clen, len(ctx)) + 1):
            nd = self.nodes.get(ctx[len(ctx) - j:])
            if nd is None:
                break
            bow = F32(bow + nd[0])
            if w in nd[1]:
                logp, bow = nd[1][w], F32(0)
        return F32(logp + bow)

    def context_prob(self, ctx: tuple) -> F32:
        joint = F32(0)
        for j, w in enumerate(ctx):
            if j == 0 and w == "<s>":
                w = "</s>"
            wp = self.word_prob(w, ctx[:j], min(j, self.order - 1))
            if wp != -np.inf or w not in self.nonevents:
                joint = F32(joint + wp)
        return joint

    def compute_bow(self, ctx: tuple):
        nd = self.nodes[ctx]
        num, den = 1.0, 1.0
        for w, lp in nd[1].items():
            num -= self.p(lp)
            if ctx:
                den -= self.p(self.word_prob(w, ctx, len(ctx) - 1))
        num = 0.0 if abs(num) < EPS else num
        den = 0.0 if abs(den) < EPS else den
        if den < EPS and num > EPS:
            scale = F32(-math.log10(1 - num))
            for w in nd[1]:
                nd[1][w] = F32(nd[1][w] + scale)
            return True, 0.0, 0.0
        if num < 0:
            return False, num, den
        if den <= 0:
            return num <= EPS, 0.0, 0.0
        return True, num, den

    def prune(self, threshold: float, minorder: int) -> None:
        lowest = minorder - 1 if minorder >= 1 else 10**9
        for i in range(self.order - 1, 0, -1):
            if i < lowest:
                break
            on_suffix_path = {c[1:] for c in self.nodes if len(c) == i + 1}
            for ctx in sorted(c for c in self.nodes if len(c) == i):
                nd = self.nodes[ctx]
                ok, num, den = self.compute_bow(ctx)
                if not ok:
                    continue
                cprob = self.context_prob(ctx)
                all_pruned = True
                for w in sorted(nd[1]):
                    lp = nd[1][w]
                    bo = self.word_prob(w, ctx, i - 1)
                    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
                        new_bow = F32(np.log10(num + self.p(lp)) - np.log10(den + self.p(bo)))
                        dprob = F32(F32(bo + new_bow) - lp)
                        dh = -self.p(cprob) * (self.p(lp) * float(dprob) + num * float(F32(new_bow - nd[0])))
                        change = (0.0 if dh == -np.inf else float(np.exp(np.float64(dh) * LN10))) - 1.0
                    pruned = threshold > 0 and change < threshold and (ctx + (w,)) not in self.nodes
                    if pruned:
                        del nd[1][w]
                    else:
                        all_pruned = False
                if all_pruned and ctx not in on_suffix_path:
                    del self.nodes[ctx]
        self.recompute()

    def recompute(self) -> None:
        ok, num, _den = self.compute_bow(())
        if ok:
            num = 0.0 if num < EPS else num
            uni = self.nodes[()][1]
            for w in self.events:
                uni.setdefault(w, F32(-np.inf))
            zero = [w for w in self.events if uni[w] == -np.inf]
            if zero:
                for w in zero:
                    uni[w] = F32(math.log10(num / len(zero))) if num > 0 else F32(-np.inf)
            else:
                for w in self.events:
                    uni[w] = F32(math.log10(self.p(uni[w]) + num / len(self.events)))
        for i in range(1, self.order):
            for ctx in [c for c in self.nodes if len(c) == i]:
                ok, num, den = self.compute_bow(ctx)
                if not ok:
                    self.nodes[ctx][0] = F32(-np.inf)
                elif num < EPS and den < EPS:
                    self.nodes[ctx][0] = F32(0)
                else:
                    with np.errstate(divide="ignore"):
                        self.nodes[ctx][0] = F32(np.log10(num) - np.log10(den))

    def entries(self) -> dict:
        out = {}
        for ctx, (_b, probs) in self.nodes.items():
            for w, lp in probs.items():
                g = ctx + (w,)
                nd = self.nodes.get(g) if len(g) < self.order else None
                out[g] = (float(lp), None if nd is None else float(nd[0]))
        return out


def _literal_prune(arpa_text: str, order: int, threshold: float, minorder: int, open_vocab: bool = False) -> dict:
    entries = parse_arpa_entries(arpa_text)
    words = sorted({g[0] for g in entries if len(g) == 1} | {"<s>", "</s>"})
    nonevents = {"<s>", "-pau-"} | (set() if open_vocab else {"<unk>"})
    trie = _Trie(entries, order, nonevents, [w for w in words if w not in nonevents])
    trie.prune(threshold, minorder)
    return trie.entries()


def _assert_entries_close(ours: dict, theirs: dict, what: str) -> None:
    assert set(ours) == set(theirs), (what, sorted(set(ours) ^ set(theirs))[:10])
    for g, (p, bw) in theirs.items():
        q, c = ours[g]
        assert (p == q) or abs(p - q) <= 1e-6 * max(1.0, abs(p)), (what, g, p, q)
        assert (bw is None) == (c is None), (what, g, bw, c)
        if bw is not None:
            assert (bw == c) or abs(bw - c) <= 1e-6 * max(1.0, abs(bw)), (what, g, bw, c)


@pytest.mark.parametrize("order,smoothing,interpolate,threshold,minorder,text", [
    (3, "kn", False, 1e-5, 2, "corpora/sp.train"),
    (4, "kn", False, 1e-5, 2, "corpora/sp.train"),
    (4, "kn", True, 3e-6, 3, "corpora/sp.train"),
    (4, "gt", False, 1e-4, 2, "corpora/sp.train"),
    (3, "wb", True, 1e-5, 2, "corpora/sp.train"),
    (3, "wb", False, 1e-4, 1, "in/sp.pau.train"),
    pytest.param(4, "kn", False, 1e-6, 2, "corpora/doc.train", marks=pytest.mark.slow),
    pytest.param(3, "wb", True, 1e-5, 3, "in/doc.pau.train", marks=pytest.mark.slow),
])
def test_vectorised_prune_equals_the_literal_trie_algorithm(order, smoothing, interpolate, threshold, minorder, text, tmp_path):
    lm = estimate(read_text(_ref(*text.split("/")))[0], order=order, smoothing=smoothing,
                  interpolate=interpolate, cutoffs="none")
    src = tmp_path / "lm.arpa"
    lm.write_arpa(src)
    loaded = NgramLM.read_arpa(src, order=order)
    pruned = prune(loaded, threshold, min_order=minorder)
    ours = parse_arpa_entries(_arpa(pruned, tmp_path))
    theirs = _literal_prune(src.read_text(), order, threshold, minorder)
    _assert_entries_close(ours, theirs, f"{text} o{order} {smoothing}")
    assert sum(pruned.ngram_counts().values()) < sum(loaded.ngram_counts().values())


def _arpa(lm: NgramLM, tmp_path) -> str:
    path = tmp_path / "out.arpa"
    lm.write_arpa(path)
    return path.read_text()


# ==================================================================== 3. properties
@pytest.fixture(scope="module")
def sp_lm() -> NgramLM:
    return estimate(_sents("sp.train"), order=3, smoothing="kn", interpolate=False)


def test_threshold_zero_prunes_nothing(sp_lm, tmp_path):
    same = prune(sp_lm, 0)
    assert same is not sp_lm
    assert _arpa(same, tmp_path) == _arpa(sp_lm, tmp_path)
    assert same.ngram_counts() == sp_lm.ngram_counts()
    assert prune(sp_lm, 0.0, min_order=3).ngram_counts() == sp_lm.ngram_counts()


def test_huge_threshold_leaves_what_min_order_protects(sp_lm):
    counts = sp_lm.ngram_counts()
    only_unigrams = prune(sp_lm, 1e30)
    assert only_unigrams.ngram_counts() == {1: counts[1], 2: 0, 3: 0}
    keep_bigrams = prune(sp_lm, 1e30, min_order=3)
    assert keep_bigrams.ngram_counts() == {1: counts[1], 2: counts[2], 3: 0}
    # minorder beyond the order, or 0 (SRILM's unsigned minorder - 1 wraps round): nothing pruned
    assert prune(sp_lm, 1e30, min_order=4).ngram_counts() == counts
    assert prune(sp_lm, 1e30, min_order=0).ngram_counts() == counts
    # the unigram-only model is a proper distribution, the same for every history
    v = only_unigrams.vocab
    rows = only_unigrams.logprobs([(v.bos_id,), (v.bos_id, v.id(_sents("sp.train")[0][0]))])
    assert np.allclose(rows[0], rows[1])
    assert abs(np.sum(10.0 ** rows[0]) - 1.0) < 1e-5


def test_pruned_model_is_normalised(sp_lm):
    pruned = prune(sp_lm, 1e-5)
    v = pruned.vocab
    sents = _sents("sp.train")
    states = {()} | {(v.bos_id,)}
    for s in sents[:40]:
        ids = [v.bos_id] + [v.id(w) for w in s]
        states.update(tuple(ids[j:j + 2]) for j in range(len(ids) - 1))
        states.update((t,) for t in ids)
    rows = pruned.logprobs(sorted(states))
    sums = np.sum(10.0 ** rows, axis=1)
    assert np.all(np.abs(sums - 1.0) < 1e-5), (sums.min(), sums.max())


def test_more_threshold_prunes_a_superset(sp_lm):
    def grams(lm):
        return {k: {tuple(r) for r in lm.ngrams(k)[0].tolist()} for k in (1, 2, 3)}

    prev = grams(sp_lm)
    sizes = [sum(map(len, prev.values()))]
    for t in (1e-7, 1e-6, 1e-5, 1e-4, 1e-3, 1e-2):
        cur = grams(prune(sp_lm, t))
        for k in (1, 2, 3):
            assert cur[k] <= prev[k], (t, k)
        sizes.append(sum(map(len, cur.values())))
        prev = cur
    assert sizes == sorted(sizes, reverse=True) and sizes[-1] < sizes[0]


def test_pruning_keeps_the_arpa_prefix_invariant(sp_lm, tmp_path):
    # every prefix of an n-gram is an n-gram with a backoff weight; no dangling weight
    pruned = prune(sp_lm, 1e-4)
    e = parse_arpa_entries(_arpa(pruned, tmp_path))
    for g in e:
        if len(g) > 1:
            assert g[:-1] in e and e[g[:-1]][1] is not None, g
    ctx = {g[:-1] for g in e if len(g) > 1}
    for g, (_p, bw) in e.items():
        if bw is not None and len(g) == 2:
            assert g in ctx or any(h[1:] == g for h in ctx if len(h) == 2), g


def test_prune_does_not_modify_its_input(sp_lm, tmp_path):
    before = _arpa(sp_lm, tmp_path)
    prune(sp_lm, 1e-4)
    assert _arpa(sp_lm, tmp_path) == before


@pytest.mark.parametrize("threshold", [-1e-5, float("nan"), float("inf"), "1e-5", True, None])
def test_bad_threshold_raises_config_error(sp_lm, threshold):
    with pytest.raises(ConfigError, match="threshold"):
        prune(sp_lm, threshold)


@pytest.mark.parametrize("min_order", [-1, 1.5, "2", True])
def test_bad_min_order_raises_config_error(sp_lm, min_order):
    with pytest.raises(ConfigError, match="min_order"):
        prune(sp_lm, 1e-5, min_order=min_order)


def test_not_a_model_raises_config_error():
    with pytest.raises(ConfigError, match="NgramLM"):
        prune({"a": 1}, 1e-5)
