"""The n-gram engine reproduces SRILM 1.7.3 and KenLM on the golden files in ../shared/reference.

Every configuration of reference/srilm/manifest.json is run through the same command lines
(motionlm-ngram-count, motionlm-ngram): same n-gram set, every value within 1e-6, ppl output and
-debug 2 output printed identically, the -debug 1 count log line for line, the failing
configurations failing. A fast subset runs by default; the full sweep is marked slow.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import re
import shlex
from pathlib import Path

import numpy as np
import pytest

from conftest import SHARED, shared_path
from motionlm.lm.ngram import NgramLM, estimate
from motionlm.lm.ngram.cli import ngram_count_main, ngram_main
from motionlm.lm.ngram.counts import read_text
from test_ngram import run_cli

REF = SHARED / "reference" / "srilm"


def _manifest() -> dict:
    p = REF / "manifest.json"
    return json.loads(p.read_text()) if p.exists() else {"full": {}, "estimation_failed": [], "cv_5fold_shapepose": {}}


MANIFEST = _manifest()
FAST_FULL = re.compile(r"^(tiny\..*|shapepose\.o3\..*|shapepose\.o5\.(kn|wbint|gt)\.default)$")


def _params(tags, fast_re):
    return [pytest.param(t, id=t, marks=() if fast_re.match(t) else pytest.mark.slow) for t in tags]


def parse_arpa_entries(text: str) -> dict[tuple[str, ...], tuple[float, float | None]]:
    entries: dict = {}
    k = 0
    for line in text.split("\n"):
        m = re.match(r"\\(\d+)-grams:", line)
        if m:
            k = int(m.group(1))
            continue
        if k and line and not line.startswith("\\"):
            f = line.split("\t")
            entries[tuple(f[1].split(" "))] = (float(f[0]), float(f[2]) if len(f) > 2 else None)
    return entries


def _normalise_log(text: str) -> list[str]:
    # SRILM walks contexts in hash order, so its retry warnings come in another order, and their
    # printed leftover (1 - sum p, ~1e-16) depends on the summation order: compare as multisets.
    return sorted(re.sub(r"^warning: \S+ backoff probability mass", "warning: X backoff probability mass", ln)
                  for ln in text.split("\n"))


def _cmd(cmd: str, tmp_path: Path, flag: str) -> list[str]:
    argv = shlex.split(cmd)[1:]
    i = argv.index(flag)
    argv[i + 1] = str(tmp_path / argv[i + 1])
    return argv


@pytest.mark.parametrize("tag", _params(list(MANIFEST["full"]), FAST_FULL))
def test_manifest_configuration_reproduces_srilm(tag, tmp_path, monkeypatch):
    ref = shared_path("reference", "srilm")
    entry = MANIFEST["full"][tag]
    monkeypatch.chdir(ref / "corpora")  # SRILM's outputs name the files as given on its command line
    count_argv = _cmd(entry["train_cmd"], tmp_path, "-lm")
    rc, _, err = run_cli(ngram_count_main, count_argv + ["-debug", "1"])
    golden_log = (ref / "count-logs" / f"{tag}.count.log").read_text()
    assert _normalise_log(err + f"rc={rc}\n") == _normalise_log(golden_log)
    arpa = Path(count_argv[count_argv.index("-lm") + 1])
    if tag in MANIFEST["estimation_failed"]:
        assert rc == 1 and not arpa.exists()
        return
    assert rc == 0
    ours = parse_arpa_entries(arpa.read_text())
    theirs = parse_arpa_entries((ref / "arpa" / f"{tag}.arpa").read_text())
    assert set(ours) == set(theirs)
    for g, (p, b) in theirs.items():
        q, c = ours[g]
        assert abs(p - q) <= 1e-6, (g, p, q)
        assert (b is None) == (c is None), g
        if b is not None:
            assert abs(b - c) <= 1e-6, (g, b, c)
    ppl_argv = _cmd(entry["ppl_cmd"], tmp_path, "-lm")
    rc, out, _ = run_cli(ngram_main, ppl_argv)
    assert rc == 0
    assert out == (ref / "ppl" / f"{tag}.ppl").read_text()
    rc, out, err = run_cli(ngram_main, ppl_argv + ["-debug", "2"])
    assert err + out == (ref / "ppl" / f"{tag}.ppl.debug2").read_text()


CV_CONFIGS = sorted({t.rsplit(".fold", 1)[0] for t in MANIFEST["cv_5fold_shapepose"]})
FAST_CV = re.compile(r"^shapepose\.o3\.")


@pytest.mark.parametrize("config", _params(CV_CONFIGS, FAST_CV))
def test_cross_validation_folds_reproduce_srilm(config, tmp_path, monkeypatch):
    ref = shared_path("reference", "srilm")
    monkeypatch.chdir(ref / "corpora")
    template = MANIFEST["full"][config]
    for k in range(5):
        tag = f"{config}.fold{k}"
        argv = _cmd(template["train_cmd"], tmp_path, "-lm")
        argv[argv.index("-text") + 1] = f"fold{k}.train"
        argv[argv.index("-lm") + 1] = str(tmp_path / f"{tag}.arpa")
        rc, _, err = run_cli(ngram_count_main, argv + ["-debug", "1"])
        assert _normalise_log(err + f"rc={rc}\n") == _normalise_log((ref / "count-logs" / f"{tag}.count.log").read_text())
        golden = (ref / "cv" / f"{tag}.ppl").read_text()
        if golden.startswith("ESTIMATION FAILED"):
            assert rc == 1 and not (tmp_path / f"{tag}.arpa").exists()
            continue
        assert rc == 0
        order = template["ppl_cmd"].split()[2]
        rc, out, _ = run_cli(ngram_main, ["-order", order, "-lm", str(tmp_path / f"{tag}.arpa"), "-ppl", f"fold{k}.test"])
        assert out == golden


@pytest.mark.parametrize("order", [2, pytest.param(3), pytest.param(4, marks=pytest.mark.slow),
                                   pytest.param(5, marks=pytest.mark.slow), pytest.param(6, marks=pytest.mark.slow)])
def test_interpolated_kn_with_unk_and_no_cutoffs_matches_kenlm_lmplz(order):
    ref = shared_path("reference", "kenlm")
    sents, _ = read_text(shared_path("reference", "srilm", "corpora", "shapepose.txt"))
    ours = estimate(sents, order=order, smoothing="kn", interpolate=True, unk=True, cutoffs="none")
    kenlm_lm = NgramLM.read_arpa(ref / f"shapepose.o{order}.arpa")

    def entries(lm):
        out = {}
        for k in range(1, lm.order + 1):
            ids, lp, bw = lm.ngrams(k)
            for row, p, b in zip(ids.tolist(), lp.tolist(), bw.tolist()):
                out[tuple(lm.vocab.token(t) for t in row)] = (p, 0.0 if b != b else b)
        return out

    a, b = entries(ours), entries(kenlm_lm)
    assert set(a) == set(b)
    for g in a:
        if g == ("<s>",):  # -99 (SRILM) vs 0 (KenLM): never predicted
            assert a[g][0] == -np.inf and b[g][0] == 0.0
            assert abs(a[g][1] - b[g][1]) <= 1e-6
            continue
        # <unk> gets the leftover unigram mass, computed from float32-rounded probabilities (and
        # SRILM's float32 uniform floor); the compat page measures SRILM vs KenLM at ~4e-6 there
        tol = 5e-6 if g == ("<unk>",) else 1e-6
        assert abs(a[g][0] - b[g][0]) <= tol, g
        assert abs(a[g][1] - b[g][1]) <= tol, g


def _kenlm_scores(model, sentence: list[str]) -> list[float]:
    return [s[0] for s in model.full_scores(" ".join(sentence))]


def _our_scores(lm, sentence: list[str]) -> list[float]:
    st = lm.initial_state()
    out = []
    for w in sentence + ["</s>"]:
        wid = lm.vocab.get(w, lm.vocab.unk_id)
        out.append(float(lm.logprobs([st])[0, wid]))
        st = lm.advance(st, wid)
    return out


@pytest.mark.parametrize("smoothing,interpolate,unk", [("kn", True, True), ("gt", False, False), ("wb", True, True)])
def test_kenlm_module_reads_our_5gram_and_scores_like_us(smoothing, interpolate, unk, tmp_path):
    kenlm = pytest.importorskip("kenlm")
    sents, _ = read_text(shared_path("reference", "srilm", "corpora", "shapepose.txt"))
    lm = estimate(sents, order=5, smoothing=smoothing, interpolate=interpolate, unk=unk)
    path = tmp_path / "shapepose.o5.arpa"
    lm.write_arpa(path)
    with contextlib.redirect_stderr(io.StringIO()):
        model = kenlm.Model(str(path))
    assert model.order == 5
    for s in sents[:60] + [["sp001", "never_seen_pose", "sp002"]] * unk:
        theirs, ours = _kenlm_scores(model, s), _our_scores(lm, s)
        np.testing.assert_allclose(ours, theirs, atol=1e-5)


def test_we_read_kenlm_arpa_files_and_reproduce_kenlm_scores():
    kenlm = pytest.importorskip("kenlm")
    path = shared_path("reference", "kenlm", "shapepose.o4.arpa")
    ours = NgramLM.read_arpa(path)
    assert ours.order == 4 and ours.open_vocabulary
    with contextlib.redirect_stderr(io.StringIO()):
        model = kenlm.Model(str(path))
    sents, _ = read_text(shared_path("reference", "srilm", "corpora", "fold1.test"))
    for s in sents + [["sp010", "unknown_pose", "sp011"]]:
        np.testing.assert_allclose(_our_scores(ours, s), _kenlm_scores(model, s), atol=1e-6)


def test_open_vocabulary_cv_perplexities_match_srilm_ngram_unk(tmp_path):
    """kenlm/cv_compare.txt: ngram-count -kndiscount -interpolate -unk -gtNmin 1, ngram -unk, 5 folds."""
    ref = shared_path("reference", "kenlm", "cv_compare.txt")
    corpora = shared_path("reference", "srilm", "corpora")
    from motionlm.errors import EstimationError
    from motionlm.lm.scoring import perplexity

    checked = 0
    for line in ref.read_text().splitlines()[1:]:
        m = re.match(r"(\d) (\d) \| \S+ \S+\s+\| (.*?) \|", line)
        order, k, srilm = int(m.group(1)), int(m.group(2)), m.group(3).strip()
        train, _ = read_text(corpora / f"fold{k}.train")
        test, _ = read_text(corpora / f"fold{k}.test")
        try:
            lm = estimate(train, order=order, smoothing="kn", interpolate=True, unk=True, cutoffs="none")
        except EstimationError as e:
            assert srilm.startswith("SRILM ESTIMATION FAILED") and e.order == order
            continue
        lm.write_arpa(tmp_path / "m.arpa")  # ngram reads the %.7g text back: do the same
        res = perplexity(NgramLM.read_arpa(tmp_path / "m.arpa", order=order, unk=True), test)
        assert f"ppl= {res.ppl:.7g}" == srilm, (order, k)
        checked += 1
    assert checked == 24


def test_cv_summary_pooled_and_mean_perplexities_follow_from_the_folds():
    """cv/summary.txt's numbers for order 3 WB follow from our fold results (mean and pooled)."""
    ref = shared_path("reference", "srilm")
    from motionlm.lm.scoring import perplexity

    results = []
    for k in range(5):
        train, _ = read_text(ref / "corpora" / f"fold{k}.train")
        test, _ = read_text(ref / "corpora" / f"fold{k}.test")
        lm = estimate(train, order=3, smoothing="wb")
        results.append(perplexity(lm, test))
    pooled = sum(results[1:], results[0])
    mean_ppl = sum(r.ppl for r in results) / 5
    line = next(ln for ln in (ref / "cv" / "summary.txt").read_text().splitlines() if re.match(r"^3 wb\s+default", ln))
    nums = [float(x) for x in re.findall(r"\d+\.\d+", line)]
    assert math.isclose(mean_ppl, nums[0], abs_tol=6e-5)
    assert math.isclose(pooled.ppl, nums[1], abs_tol=6e-5)
