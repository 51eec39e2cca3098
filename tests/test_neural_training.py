"""Training neural pose LMs: resume, early stopping, TensorBoard logs, CV against a unigram, the app."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
import torch

from motionlm.corpus import PoseCorpus
from motionlm.errors import CheckpointError
from motionlm.lm.crossval import cross_validate
from motionlm.lm.neural import NeuralConfig, fit_from_config, load_scorer, train
from motionlm.lm.scoring import Vocabulary
from motionlm.pipeline.jobs import train_job
from motionlm.study.jobs import CVSettings, run_cv_job

from conftest import shared_path

PROJECT_ROOT = Path(__file__).resolve().parents[1]
KINDS = ("lstm", "transformer")


@pytest.fixture(scope="module")
def shapepose() -> PoseCorpus:
    return PoseCorpus.from_srilm_text(shared_path("reference", "srilm", "corpora", "shapepose.txt"))


@pytest.fixture(scope="module")
def sentences(shapepose) -> list[list[str]]:
    return shapepose.token_lists()[:40]


def tiny(kind: str, **over) -> NeuralConfig:
    base = dict(kind=kind, d_model=16, n_layers=1, n_heads=2, d_ff=32, dropout=0.3, lr=0.01, epochs=6,
                batch_size=8, patience=50, warmup_steps=3, progress=False)
    base.update(over)
    return NeuralConfig(**base)


class Interrupt(Exception):
    pass


@pytest.mark.parametrize("kind", KINDS)
def test_interrupted_and_resumed_training_ends_with_the_same_weights(tmp_path, sentences, kind):
    cfg = tiny(kind)
    straight = train(sentences, cfg, seed=3, run_dir=tmp_path / "straight")

    def kill_after_epoch_3(stats):
        if stats.epoch == 3:
            raise Interrupt

    with pytest.raises(Interrupt):
        train(sentences, cfg, seed=3, run_dir=tmp_path / "resumed", on_epoch_end=kill_after_epoch_3)
    assert not (tmp_path / "resumed" / "model.pt").exists()
    resumed = train(sentences, cfg, seed=3, run_dir=tmp_path / "resumed")
    assert resumed.resumed_from_epoch == 3
    a, b = straight.model.state_dict(), resumed.model.state_dict()
    assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)
    assert [h.train_loss_nats for h in resumed.history] == [h.train_loss_nats for h in straight.history]
    # the last epoch's weights too (the kept ones may come from an epoch before the interruption)
    last_a = torch.load(tmp_path / "straight" / "last.pt", weights_only=True)["state_dict"]
    last_b = torch.load(tmp_path / "resumed" / "last.pt", weights_only=True)["state_dict"]
    assert all(torch.equal(last_a[k], last_b[k]) for k in last_a)


def test_same_seed_same_weights_other_seed_other_weights(sentences):
    w = [train(sentences, tiny("lstm", epochs=2), seed=s).model.embedding.weight for s in (0, 0, 1)]
    assert torch.equal(w[0], w[1]) and not torch.equal(w[0], w[2])


def test_training_leaves_torch_global_generator_alone(sentences):
    torch.manual_seed(123)
    expected = torch.rand(3)
    torch.manual_seed(123)
    train(sentences, tiny("transformer", epochs=1), seed=0)
    assert torch.equal(torch.rand(3), expected)


def test_a_finished_run_directory_is_reused_not_retrained(tmp_path, sentences):
    first = train(sentences, tiny("lstm", epochs=2), seed=0, run_dir=tmp_path)
    again = train(sentences, tiny("lstm", epochs=2), seed=0, run_dir=tmp_path)
    assert again.checkpoint_path == tmp_path / "model.pt"
    assert torch.equal(first.model.embedding.weight, again.model.embedding.weight)


def test_resuming_another_runs_checkpoint_is_refused(tmp_path, sentences):
    with pytest.raises(Interrupt):
        train(sentences, tiny("lstm"), seed=0, run_dir=tmp_path, on_epoch_end=lambda s: (_ for _ in ()).throw(Interrupt))
    with pytest.raises(CheckpointError, match="last.pt: this checkpoint belongs to another run"):
        train(sentences, tiny("lstm", lr=0.001), seed=0, run_dir=tmp_path)
    assert train(sentences, tiny("lstm", lr=0.001, resume=False, epochs=1), seed=0, run_dir=tmp_path).history


def test_early_stopping_keeps_the_best_validation_epoch(sentences):
    result = train(sentences, tiny("lstm", lr=0.05, epochs=60, patience=3, dropout=0.0, d_model=32), seed=0)
    assert result.stopped_early and len(result.history) < 60
    val = [h.val_loss_nats for h in result.history]
    assert result.best_epoch == int(np.argmin(val)) + 1 == len(val) - 3
    assert result.best_val_loss_nats == min(val)


def test_validation_split_is_carved_from_the_training_sentences_only(sentences):
    result = train(sentences, tiny("lstm", epochs=1, val_fraction=0.25), seed=0)
    assert (result.n_train_sentences, result.n_val_sentences) == (30, 10)
    # the vocabulary is that of every training sentence (validation part included): OOVs match SRILM's
    assert result.vocab == Vocabulary.build(t for s in sentences for t in s)


def test_tensorboard_logs_hold_scalars_the_settings_and_the_embedding(tmp_path, sentences):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    train(sentences, tiny("transformer", epochs=3), seed=0, run_dir=tmp_path)
    acc = EventAccumulator(str(tmp_path / "tb"))
    acc.Reload()
    scalars = set(acc.Tags()["scalars"])
    assert {"train/loss", "train/ppl", "train/lr", "val/loss", "val/ppl", "hparam/best_val_ppl"} <= scalars
    assert [e.step for e in acc.Scalars("val/ppl")] == [1, 2, 3]
    # no HParams session per training run: the CV job's run is the HParams row (tests/test_tensorboard_hparams.py)
    with pytest.raises(KeyError):
        acc.PluginTagToContent("hparams")
    text = acc.Tensors("config/text_summary")[0].tensor_proto.string_val[0].decode()
    assert "kind: transformer" in text and "d_model: 16" in text and "seed: 0" in text
    projector = (tmp_path / "tb" / "projector_config.pbtxt").read_text()
    assert "token_embedding" in projector and "metadata.tsv" in projector


# ---- cross-validation against the unigram -------------------------------------------------------------
class MLUnigram:
    """Closed-vocabulary maximum-likelihood unigram over the training tokens and </s>."""

    def __init__(self, train_sentences):
        counts = Counter(t for s in train_sentences for t in s)
        counts["</s>"] = len(train_sentences)
        self.vocab = Vocabulary.build(counts)
        total = sum(counts.values())
        self._row = np.full(len(self.vocab), -np.inf)
        for tok, n in counts.items():
            self._row[self.vocab.id(tok)] = math.log10(n / total)

    def initial_state(self):
        return ()

    def logprobs(self, states):
        return np.tile(self._row, (len(states), 1))

    def advance(self, state, token):
        return ()


def _unigram_fit(train_sentences, fold):
    try:
        from motionlm.lm.ngram import estimate
    except ImportError:
        return MLUnigram(train_sentences)
    return estimate(train_sentences, order=1)


def test_both_architectures_beat_the_unigram_on_two_folds(shapepose):
    folds = shapepose.folds(5)[:2]
    unigram = cross_validate(shapepose, _unigram_fit, folds=folds)
    for kind in KINDS:
        cfg = {**tiny(kind, d_model=32, epochs=25, patience=5).to_dict()}
        neural = cross_validate(shapepose, lambda tr, f: fit_from_config(cfg, tr, seed=0, run_dir=None), folds=folds)
        assert neural.status == "ok"
        assert neural.pooled.oovs == unigram.pooled.oovs  # the same tokens scored: one table
        assert neural.pooled.denominator == unigram.pooled.denominator
        assert neural.pooled.ppl < unigram.pooled.ppl


@pytest.mark.slow
@pytest.mark.parametrize("corpus_name", ["shapepose", "default"])
@pytest.mark.parametrize("kind", KINDS)
def test_default_sizes_beat_the_unigram_in_five_fold_cv(tmp_path, shapepose, kind, corpus_name):
    from conftest import compose_app

    if corpus_name == "default":
        from conftest import default_corpus

        corpus = default_corpus(0)[0]
    else:
        corpus = shapepose
    cfg = compose_app("train", [f"model={kind}", "model.progress=false"])["model"]
    unigram = cross_validate(corpus, _unigram_fit, n_folds=5)
    neural = run_cv_job(corpus, cfg, run_dir=tmp_path, cv=CVSettings(n_folds=5, seed=0), tensorboard=False).metrics
    assert neural["status"] == "ok" and neural["pooled"]["ppl"] < unigram.pooled.ppl
    assert all(f["best_epoch"] >= 1 for f in neural["folds"])


def test_an_empty_training_fold_is_recorded_as_a_failed_fold(shapepose):
    from motionlm.corpus import Fold

    folds = [Fold(0, (), tuple(range(len(shapepose))))]  # no training motion at all
    cfg = tiny("lstm").to_dict()
    cv = cross_validate(shapepose, lambda tr, f: fit_from_config(cfg, tr, seed=0, run_dir=None), folds=folds)
    assert cv.status == "failed" and "EmptyTrainingSetError" in cv.error and "empty fold" in cv.error


# ---- the app ---------------------------------------------------------------------------------------
def test_train_job_writes_metrics_in_the_sweep_schema_and_loadable_fold_checkpoints(tmp_path, shapepose):
    small = tmp_path / "small.txt"
    small.write_text(shapepose.subset(range(30)).to_srilm_text())
    cfg = {"model": tiny("lstm", epochs=2).to_dict(), "seed": 0, "cv": {"n_folds": 3, "fold_seed": None},
           "corpus": {"source": "srilm_text", "path": str(small)}}
    run = tmp_path / "run"
    metrics = train_job(cfg, run).metrics
    on_disk = json.loads((run / "metrics.json").read_text())
    assert on_disk["kind"] == "lstm" and on_disk["status"] == "ok" and on_disk["n_folds"] == 3
    assert on_disk["config"]["model.d_model"] == 16 and on_disk["provenance"]["seed"] == 0
    assert on_disk["config"]["corpus.n_motions"] == 30 and on_disk["config"]["corpus.source"] == "srilm_text"
    assert {"ppl", "ppl1", "oovs", "best_epoch", "train_seconds"} <= set(on_disk["folds"][0])
    assert math.isclose(on_disk["pooled"]["ppl"], metrics["pooled"]["ppl"])
    assert json.loads((run / "provenance.json").read_text()) == on_disk["provenance"]
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    acc = EventAccumulator(str(run / "tb"))
    acc.Reload()
    assert "cv/pooled_ppl" in acc.Tags()["scalars"] and acc.PluginTagToContent("hparams")
    assert math.isclose(acc.Scalars("cv/pooled_ppl")[0].value, metrics["pooled"]["ppl"], rel_tol=1e-6)
    for k in range(3):
        scorer = load_scorer(run / f"fold{k}" / "model.pt")
        assert (run / f"fold{k}" / "tb").is_dir() and scorer.config.kind == "lstm"
    # and the model fitted on all 30 motions, saved for the planner
    saved = json.loads((run / "model" / "model.json").read_text())
    assert saved["model"] == {"kind": "lstm", "checkpoint": "model.pt"} and saved["n_sentences"] == 30
    assert saved["corpus"]["source"] == "srilm_text" and load_scorer(run / "model" / "model.pt").config.kind == "lstm"


def test_train_job_refuses_a_misspelt_model_key_before_any_fold(tmp_path, shapepose):
    from motionlm.errors import ConfigError

    cfg = {"model": {**tiny("lstm").to_dict(), "d_modle": 16}, "seed": 0, "cv": {"n_folds": 3}, "corpus": {"source": "default"}}
    with pytest.raises(ConfigError, match="d_modle"):
        train_job(cfg, tmp_path)
    assert not any(tmp_path.iterdir())


@pytest.mark.slow
def test_train_app_runs_as_a_hydra_multirun_grid(tmp_path):
    corpus = shared_path("reference", "srilm", "corpora", "shapepose.txt")
    cmd = [sys.executable, str(PROJECT_ROOT / "experiments" / "train.py"), "-m", "model=lstm,transformer",
           "model.dropout=0.1,0.3", "corpus.source=srilm_text", f"corpus.path={corpus}", "cv.n_folds=2", "model.epochs=2",
           "model.progress=false",
           f"hydra.sweep.dir={tmp_path}"]
    done = subprocess.run(cmd, cwd=PROJECT_ROOT, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    runs = sorted(tmp_path.glob("*/metrics.json"))
    assert len(runs) == 4
    kinds = sorted(json.loads(p.read_text())["kind"] for p in runs)
    assert kinds == ["lstm", "lstm", "transformer", "transformer"]
    assert all((p.parent / "config.yaml").exists() and (p.parent / "fold1" / "model.pt").exists() for p in runs)


# ---- devices and precision ---------------------------------------------------------------------------

def test_device_auto_is_the_cpu_here_and_cuda_without_a_gpu_is_refused(sentences):
    from motionlm.errors import ConfigError
    from motionlm.lm.neural.model import resolve_device

    assert resolve_device("auto").type == ("cuda" if torch.cuda.is_available() else "cpu")
    assert resolve_device("cpu") == torch.device("cpu")
    with pytest.raises(ConfigError, match="model.device"):
        NeuralConfig(kind="lstm", device="gpu")
    if not torch.cuda.is_available():
        with pytest.raises(ConfigError, match="no CUDA device"):
            train(sentences, tiny("lstm", device="cuda", epochs=1), seed=0)


def test_cpu_training_is_deterministic_with_and_without_mixed_precision(sentences):
    for amp in (False, True):
        w = [train(sentences, tiny("transformer", epochs=2, device="cpu", amp=amp), seed=0).model.embedding.weight
             for _ in range(2)]
        assert torch.equal(w[0], w[1]), amp
    plain = train(sentences, tiny("lstm", epochs=2, device="cpu"), seed=0).model.embedding.weight
    mixed = train(sentences, tiny("lstm", epochs=2, device="cpu", amp=True), seed=0).model.embedding.weight
    assert not torch.equal(plain, mixed)  # bfloat16 autocast changes the arithmetic
    # the device is where it runs, not what it learns: auto and cpu share one resume fingerprint here
    assert tiny("lstm", device="auto").semantic_dict() == tiny("lstm", device="cpu").semantic_dict()


@pytest.mark.skipif(not torch.cuda.is_available(), reason="no CUDA device (torch.cuda.is_available() is False)")
@pytest.mark.parametrize("kind", KINDS)
def test_cuda_training_and_scoring_match_the_cpu_closely(sentences, tmp_path, kind):
    cfg = tiny(kind, epochs=3)
    cpu = fit_from_config({**cfg.to_dict(), "device": "cpu"}, sentences, seed=0, run_dir=None)
    gpu = fit_from_config({**cfg.to_dict(), "device": "cuda"}, sentences, seed=0, run_dir=tmp_path / "g")
    assert next(gpu.model.parameters()).device.type == "cuda"
    from motionlm.lm.scoring import perplexity

    a, b = perplexity(cpu, sentences[:10]).ppl, perplexity(gpu, sentences[:10]).ppl
    assert a == pytest.approx(b, rel=0.05)
    loaded = load_scorer(tmp_path / "g" / "model.pt")  # a GPU checkpoint reads back (weights saved on the CPU)
    assert perplexity(loaded, sentences[:10]).ppl == pytest.approx(b, rel=1e-6)
    amp = fit_from_config({**cfg.to_dict(), "device": "cuda", "amp": True}, sentences, seed=0, run_dir=None)
    assert math.isfinite(perplexity(amp, sentences[:10]).ppl)


def test_a_training_cache_gives_the_same_model_without_training_again(sentences, tmp_path):
    cfg = tiny("lstm", epochs=3, cache_dir=str(tmp_path / "cache"))
    first = train(sentences, cfg, seed=2)
    assert len(list((tmp_path / "cache").glob("*.pt"))) == 1
    again = train(sentences, cfg, seed=2, run_dir=tmp_path / "run")
    a, b = first.model.state_dict(), again.model.state_dict()
    assert all(torch.equal(a[k], b[k]) for k in a)
    assert again.metrics() == first.metrics()  # the same epochs, losses and seconds as trained
    assert (tmp_path / "run" / "model.pt").exists()  # the run directory holds its model as if trained
    other = train(sentences, cfg, seed=3)  # another seed is another fingerprint: trained, cached
    assert not torch.equal(other.model.embedding.weight, first.model.embedding.weight)
    assert len(list((tmp_path / "cache").glob("*.pt"))) == 2
