"""The shared records: Vocabulary, perplexity rules, PoseCorpus folds, I/O and Table I."""

from __future__ import annotations

import math

import numpy as np
import pytest

from motionlm.corpus import PoseCorpus, PoseSentence
from motionlm.errors import CorpusFormatError, InvalidRecordError, UnknownTokenError
from motionlm.lm.scoring import EOS, UNK, Vocabulary, perplexity, sequence_log10_prob
from motionlm.segmentation.taxonomy import mirror_support, support_limbs, support_name, token_support


class UniformScorer:
    """P = 1/k over k known words and </s>; <unk> optionally scored."""

    def __init__(self, words, open_vocab=False):
        self.vocab = Vocabulary.build(words)
        self.open_vocab = open_vocab
        k = len(words) + 1 + (1 if open_vocab else 0)
        row = np.full(len(self.vocab), -math.log10(k))
        row[self.vocab.bos_id] = -np.inf
        if not open_vocab:
            row[self.vocab.unk_id] = -np.inf
        self.row = row

    def initial_state(self):
        return ()

    def logprobs(self, states):
        return np.tile(self.row, (len(states), 1))

    def advance(self, state, token):
        return (token,)


def test_perplexity_of_uniform_model_is_vocabulary_size():
    lm = UniformScorer(["a", "b", "c"])
    res = perplexity(lm, [["a", "b"], ["c"]])
    assert res.sentences == 2 and res.words == 3 and res.oovs == 0
    assert res.ppl == pytest.approx(4.0)
    assert res.ppl1 == pytest.approx(10 ** (5 * math.log10(4) / 3))


def test_oov_is_excluded_and_counted_in_closed_vocabulary():
    lm = UniformScorer(["a", "b"])
    res = perplexity(lm, [["a", "zzz", "b"]], per_token=True)
    assert res.oovs == 1 and res.words == 3
    assert res.denominator == 3  # a, b, </s>
    assert [t.kind for t in res.tokens] == ["ok", "oov", "ok", "ok"]
    assert res.tokens[-1].word == EOS


def test_open_vocabulary_scores_oov_as_unk():
    lm = UniformScorer(["a", "b"], open_vocab=True)
    res = perplexity(lm, [["a", "zzz"]])
    assert res.oovs == 0 and res.ppl == pytest.approx(4.0)


def test_pooled_result_sums_counts():
    lm = UniformScorer(["a", "b"])
    r = perplexity(lm, [["a"]]) + perplexity(lm, [["b", "a"]])
    assert r.sentences == 2 and r.words == 3


def test_sequence_log10_prob_adds_eos():
    lm = UniformScorer(["a", "b"])
    assert sequence_log10_prob(lm, ["a", "b"]) == pytest.approx(3 * -math.log10(3))


def test_vocabulary_always_has_specials_and_raises_on_unknown():
    v = Vocabulary(["x"])
    assert UNK in v and EOS in v
    with pytest.raises(UnknownTokenError, match="not in the vocabulary"):
        v.id("nope")


def test_support_names_follow_limb_order():
    assert support_name({"RH", "LF"}) == "LFRH"
    assert support_limbs("LFRFLH") == {"LF", "RF", "LH"}
    assert token_support("LFRFRH_12") == "LFRFRH"
    assert mirror_support("LFRH") == "RFLH"
    with pytest.raises(UnknownTokenError):
        token_support("sp001")


def _corpus():
    com = lambda n: np.stack([np.arange(n) * 0.3, np.zeros(n), np.full(n, 0.95)], axis=1)
    s1 = PoseSentence(tokens=("LFRF_1", "LF_1", "LFRF_2", "LFRF_1"), com_world_m=com(4),
                      start_s=np.arange(4.0), end_s=np.arange(4.0) + 1, meta={"task": "walk"})
    s2 = PoseSentence(tokens=("LFRF_1", "RF_1", "LFRF_1"), com_world_m=com(3),
                      start_s=np.arange(3.0), end_s=np.arange(3.0) + 1, meta={"task": "walk"})
    return PoseCorpus([s1, s2, s1, s2, s1])


def test_transitions_have_mean_translation():
    tr = _corpus().transitions()
    row = tr[(tr.origin == "LFRF_1") & (tr.destination == "LF_1")].iloc[0]
    assert row["count"] == 3 and row["mean_m"] == pytest.approx(0.3)


def test_folds_partition_motions_deterministically():
    c = _corpus()
    folds = c.folds(5)
    assert sorted(i for f in folds for i in f.test) == list(range(5))
    assert folds[1].test == (1,)
    assert c.folds(5, seed=3) == c.folds(5, seed=3)


def test_table1_counts_support_poses(tmp_path):
    df = _corpus().stats()
    total = df[df.group == "Total"].iloc[0]
    assert total["occurrences"] == 3 * 4 + 2 * 3
    assert df.attrs["transitions"] == 5


def test_json_and_srilm_roundtrip(tmp_path):
    c = _corpus()
    c.to_json(tmp_path / "c.json")
    back = PoseCorpus.from_json(tmp_path / "c.json")
    assert back.token_lists() == c.token_lists()
    np.testing.assert_allclose(back[0].com_world_m, c[0].com_world_m)
    c.to_srilm_text(tmp_path / "c.txt")
    assert PoseCorpus.from_srilm_text(tmp_path / "c.txt").token_lists() == c.token_lists()


def test_srilm_text_errors_are_specific(tmp_path):
    (tmp_path / "empty.txt").write_text("\n\n")
    with pytest.raises(CorpusFormatError, match="no sentences"):
        PoseCorpus.from_srilm_text(tmp_path / "empty.txt")
    (tmp_path / "bin.txt").write_bytes(b"\xff\xfe\x00\x01")
    with pytest.raises(CorpusFormatError):
        PoseCorpus.from_srilm_text(tmp_path / "bin.txt")
    with pytest.raises(CorpusFormatError, match="cannot read"):
        PoseCorpus.from_srilm_text(tmp_path / "missing.txt")


def test_folds_keep_each_group_of_motions_in_one_fold():
    sents = [PoseSentence.from_tokens(["LFRF_1", "LF_1"], meta={"group": f"walk/{i // 2:02d}"}) for i in range(10)]
    c = PoseCorpus(sents)
    for seed in (None, 4):
        folds = c.folds(5, seed=seed)
        for f in folds:
            groups_test = {sents[i].meta["group"] for i in f.test}
            groups_train = {sents[i].meta["group"] for i in f.train}
            assert groups_test and not groups_test & groups_train  # a mirrored pair never straddles two folds
        assert sorted(i for f in folds for i in f.test) == list(range(10))
    with pytest.raises(InvalidRecordError, match="groups of motions"):
        c.folds(6)
    # without groups: the SRILM reference rule, motion i in fold i % k
    plain = PoseCorpus([PoseSentence.from_tokens(["LF_1"]) for _ in range(7)])
    assert [f.test for f in plain.folds(3)] == [(0, 3, 6), (1, 4), (2, 5)]
