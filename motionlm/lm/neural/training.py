"""Training a neural pose LM: AdamW, clipping, warm-up + cosine LR, early stopping, resumable.

Data layout. Each motion is one sentence; the model reads ``<s>`` and the tokens and predicts
the tokens and ``</s>``; sentences are never concatenated, so the state is reset per sentence.
A batch holds ``batch_size`` sentences, padded at the END (causal models never look right,
so the padding changes nothing before it; padded targets are ignored)::

    inputs   <s>  LFRF_1  LF_2   LFRF_1  </s>*  </s>*        * padding
    targets  LFRF_1 LF_2  LFRF_1 </s>    -100   -100         -100 = ignored
    inputs   <s>  RF_1    </s>*  ...
    targets  RF_1 </s>    -100   ...

Losses are sums of natural-log NLL over every scored target, divided once by the number of
targets (per epoch and per split), never averages of batch means.

The validation split for early stopping is carved from the TRAINING sentences (a seeded
permutation), never from a test fold. The vocabulary is built from all training sentences
(validation part included), so the test words outside it are exactly those an n-gram trained on
the same sentences treats as OOVs.

Reproducibility and resume. ``train`` never touches torch's global generator state outside
itself: it runs in ``torch.random.fork_rng`` seeded from ``seed`` (initial weights, dropout) and
draws the batch order from its own ``torch.Generator``. After every epoch ``run_dir/last.pt``
holds the weights, optimizer, both generator states and the early-stopping counters; a run
interrupted at any point and started again on the same ``run_dir`` continues from the last
finished epoch and ends with the same weights as an uninterrupted run.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Sequence

import numpy as np
import torch
import torch.nn.functional as F
from tqdm.auto import tqdm

from motionlm.errors import CheckpointError, InvalidRecordError, MotionLMError
from motionlm.lm.neural.checkpoint import load_weights, read_checkpoint, save_checkpoint
from motionlm.lm.neural.config import NeuralConfig
from motionlm.lm.neural.model import build_model, resolve_device, torch_threads
from motionlm.lm.scoring import BOS, EOS, Vocabulary

IGNORE_INDEX = -100
FINAL_CHECKPOINT = "model.pt"
LAST_CHECKPOINT = "last.pt"
TENSORBOARD_DIR = "tb"


class EmptyTrainingSetError(MotionLMError, ValueError):
    """There is nothing to train on (an empty fold, or sentences that hold no tokens at all)."""


@dataclass(frozen=True, slots=True)
class EpochStats:
    """One epoch: mean NLL in nats per scored token (``</s>`` included) and its perplexity."""

    epoch: int
    step: int
    lr: float
    train_loss_nats: float
    train_ppl: float
    val_loss_nats: float | None
    val_ppl: float | None
    seconds: float

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


@dataclass(frozen=True, eq=False)
class TrainResult:
    """What ``train`` returns: the kept (best-validation) network and how it got there."""

    model: torch.nn.Module
    vocab: Vocabulary
    config: NeuralConfig
    history: tuple[EpochStats, ...]
    best_epoch: int
    best_val_loss_nats: float | None
    stopped_early: bool
    n_train_sentences: int
    n_val_sentences: int
    train_seconds: float
    resumed_from_epoch: int | None = None
    checkpoint_path: Path | None = None
    extra: dict = field(default_factory=dict)

    @property
    def best_val_ppl(self) -> float | None:
        return None if self.best_val_loss_nats is None else math.exp(self.best_val_loss_nats)

    def metrics(self) -> dict:
        return {"best_epoch": self.best_epoch, "best_val_loss_nats": self.best_val_loss_nats,
                "best_val_ppl": self.best_val_ppl, "epochs_run": len(self.history),
                "stopped_early": self.stopped_early, "n_train_sentences": self.n_train_sentences,
                "n_val_sentences": self.n_val_sentences, "train_seconds": self.train_seconds,
                "resumed_from_epoch": self.resumed_from_epoch}


# ---- data ---------------------------------------------------------------------------------------
def check_sentences(sentences: Sequence[Sequence[str]], *, what: str) -> list[list[str]]:
    """Sentences as lists of token strings; ``<s>``/``</s>`` inside a sentence are errors."""
    if isinstance(sentences, (str, bytes)):
        raise InvalidRecordError(f"{what}: expected a list of sentences (lists of tokens), got a string")
    out = []
    for i, sent in enumerate(sentences):
        if isinstance(sent, (str, bytes)):
            raise InvalidRecordError(f"{what}[{i}]: a sentence must be a list of tokens, got the string {sent[:40]!r}; "
                                     "split it (sentence.split())")
        toks = [str(t) for t in sent]
        for j, t in enumerate(toks):
            if t in (BOS, EOS):
                raise InvalidRecordError(f"{what}[{i}] token {j}: {t!r} inside a sentence; sentence boundaries are "
                                         "added by the model, pass only the pose tokens")
        out.append(toks)
    return out


def build_vocabulary(sentences: Sequence[Sequence[str]]) -> Vocabulary:
    """The canonical vocabulary of the training sentences (``<s>``, ``</s>``, ``<unk>`` first)."""
    return Vocabulary.build(t for s in sentences for t in s)


def make_logit_mask(vocab: Vocabulary, *, open_vocab: bool) -> torch.Tensor:
    """(V,) float: 0 for predictable tokens, -inf for ``<s>`` (and ``<unk>`` when closed)."""
    mask = torch.zeros(len(vocab))
    mask[vocab.bos_id] = -math.inf
    if not open_vocab:
        mask[vocab.unk_id] = -math.inf
    return mask


def encode(sentences: Sequence[Sequence[str]], vocab: Vocabulary) -> list[list[int]]:
    unk = vocab.unk_id
    return [[vocab.get(t, unk) for t in s] for s in sentences]


def make_batch(ids: Sequence[Sequence[int]], vocab: Vocabulary, *, ignore_ids: Sequence[int] = ()
               ) -> tuple[torch.Tensor, torch.Tensor]:
    """inputs, targets: (B, T) int64 with T = longest sentence + 1 (see the module docstring)."""
    length = max(len(s) for s in ids) + 1
    inputs = torch.full((len(ids), length), vocab.eos_id, dtype=torch.long)
    targets = torch.full((len(ids), length), IGNORE_INDEX, dtype=torch.long)
    for i, s in enumerate(ids):
        inputs[i, : len(s) + 1] = torch.tensor([vocab.bos_id, *s], dtype=torch.long)
        targets[i, : len(s) + 1] = torch.tensor([*s, vocab.eos_id], dtype=torch.long)
    for tok in ignore_ids:  # e.g. <unk> under a closed vocabulary: an OOV, not scored
        targets[targets == tok] = IGNORE_INDEX
    return inputs, targets


def split_validation(n_sentences: int, val_fraction: float, rng: np.random.Generator) -> tuple[list[int], list[int]]:
    """(train indices, validation indices), the validation part at least one sentence when > 0."""
    if val_fraction <= 0.0 or n_sentences < 2:
        return list(range(n_sentences)), []
    n_val = min(n_sentences - 1, max(1, round(val_fraction * n_sentences)))
    order = rng.permutation(n_sentences)
    val = sorted(int(i) for i in order[:n_val])
    val_set = set(val)
    return [i for i in range(n_sentences) if i not in val_set], val


def lr_at(step: int, total_steps: int, config: NeuralConfig) -> float:
    """Linear warm-up over ``warmup_steps``, then cosine decay to ``lr * min_lr_ratio``."""
    if step < config.warmup_steps:
        return config.lr * (step + 1) / config.warmup_steps
    span = max(1, total_steps - config.warmup_steps)
    progress = min(1.0, (step - config.warmup_steps) / span)
    low = config.lr * config.min_lr_ratio
    return low + 0.5 * (config.lr - low) * (1.0 + math.cos(math.pi * progress))


@torch.no_grad()
def corpus_nll_nats(model: torch.nn.Module, ids: Sequence[Sequence[int]], vocab: Vocabulary, *,
                    batch_size: int, ignore_ids: Sequence[int] = ()) -> tuple[float, int]:
    """(summed NLL in nats, number of scored targets) over ``ids``, in eval mode."""
    was_training = model.training
    model.eval()
    total, count = 0.0, 0
    for start in range(0, len(ids), batch_size):
        inputs, targets = make_batch(ids[start:start + batch_size], vocab, ignore_ids=ignore_ids)
        device = next(model.parameters()).device
        inputs, targets = inputs.to(device), targets.to(device)
        logits, _ = model(inputs)
        total += float(F.cross_entropy(logits.reshape(-1, logits.shape[-1]).double(), targets.reshape(-1),
                                       ignore_index=IGNORE_INDEX, reduction="sum"))
        count += int((targets != IGNORE_INDEX).sum())
    model.train(was_training)
    return total, count


def run_fingerprint(config: NeuralConfig, vocab: Vocabulary, seed: int, train: Sequence[Sequence[str]],
                    val: Sequence[Sequence[str]] | None) -> str:
    """sha256 of everything that determines the trained weights (a resume must match it)."""
    blob = json.dumps({"config": config.semantic_dict(), "vocab": list(vocab.tokens), "seed": seed,
                       "train": [list(s) for s in train], "val": None if val is None else [list(s) for s in val]},
                      sort_keys=True)
    return hashlib.sha256(blob.encode("utf-8")).hexdigest()


# ---- training -----------------------------------------------------------------------------------
def train(
    train_sentences: Sequence[Sequence[str]],
    config: NeuralConfig,
    *,
    seed: int,
    run_dir: str | Path | None = None,
    val_sentences: Sequence[Sequence[str]] | None = None,
    on_epoch_end: Callable[[EpochStats], None] | None = None,
) -> TrainResult:
    """Train ``config.kind`` on ``train_sentences`` (lists of pose tokens, no ``<s>``/``</s>``).

    val_sentences: the early-stopping split; by default ``config.val_fraction`` of the training
        sentences is carved off (seeded by ``seed``).
    run_dir: where ``last.pt`` (every epoch), ``model.pt`` (the kept weights) and TensorBoard
        logs (``tb/``) go; None keeps everything in memory. A run_dir holding a checkpoint of
        the same run resumes from it (``config.resume``); one of another run is a CheckpointError.
    on_epoch_end: called after each epoch's checkpoint is written (an exception raised there
        interrupts training, as a kill would).

    Raises: EmptyTrainingSetError (no training sentences or no tokens), InvalidRecordError
    (``<s>``/``</s>`` inside a sentence), CheckpointError (run_dir holds another run's checkpoint).
    """
    sentences = check_sentences(train_sentences, what="train_sentences")
    if not sentences:
        raise EmptyTrainingSetError("train_sentences is empty (an empty fold?): a neural LM needs at least one "
                                    "training sentence; check the corpus and the fold split")
    if not any(sentences):
        raise EmptyTrainingSetError(f"train_sentences: all {len(sentences)} sentences are empty; nothing to learn")
    vocab = build_vocabulary(sentences)
    if val_sentences is None:
        train_idx, val_idx = split_validation(len(sentences), config.val_fraction, np.random.default_rng(seed))
        fit_sents = [sentences[i] for i in train_idx]
        val_sents = [sentences[i] for i in val_idx]
        given_val = None
    else:
        fit_sents = sentences
        val_sents = check_sentences(val_sentences, what="val_sentences")
        given_val = val_sents
    use_val = bool(val_sents)
    fingerprint = run_fingerprint(config, vocab, seed, sentences, given_val)
    run_dir = Path(run_dir) if run_dir is not None else None
    mask = make_logit_mask(vocab, open_vocab=config.open_vocab)
    ignore_ids = () if config.open_vocab else (vocab.unk_id,)
    fit_ids = encode(fit_sents, vocab)
    val_ids = encode(val_sents, vocab)
    steps_per_epoch = math.ceil(len(fit_ids) / config.batch_size)
    total_steps = steps_per_epoch * config.epochs

    cached = Path(config.cache_dir) / f"{fingerprint[:40]}.pt" if config.cache_dir else None
    with torch_threads(config.num_threads), torch.random.fork_rng(devices=[]):
        torch.manual_seed(seed)
        model = build_model(config, len(vocab), mask).to(resolve_device(config.device))
        if run_dir is not None and config.resume and (run_dir / FINAL_CHECKPOINT).exists():
            return _finished_run(run_dir / FINAL_CHECKPOINT, model, vocab, config, fingerprint)
        if cached is not None and cached.exists():
            # the model as trained (not a resumed run): the same history, metrics and weights
            result = dataclasses.replace(_finished_run(cached, model, vocab, config, fingerprint), resumed_from_epoch=None)
            if run_dir is not None:  # the run directory holds its model as if it had trained it
                run_dir.mkdir(parents=True, exist_ok=True)
                save_checkpoint(run_dir / FINAL_CHECKPOINT, read_checkpoint(cached))
                result = dataclasses.replace(result, checkpoint_path=run_dir / FINAL_CHECKPOINT)
            return result
        result = _train_loop(model, vocab, config, seed=seed, fingerprint=fingerprint, run_dir=run_dir,
                             fit_ids=fit_ids, val_ids=val_ids if use_val else [], ignore_ids=ignore_ids,
                             steps_per_epoch=steps_per_epoch, total_steps=total_steps,
                             on_epoch_end=on_epoch_end)
        if cached is not None:
            cached.parent.mkdir(parents=True, exist_ok=True)
            save_checkpoint(cached, {"kind": "final", "config": config.to_dict(), "vocab": list(vocab.tokens),
                                     "fingerprint": fingerprint, "state_dict": _cpu(result.model.state_dict()),
                                     "history": [h.to_dict() for h in result.history], "metrics": result.metrics(),
                                     "seed": seed})
        return result


def _check_fingerprint(obj: dict, path: Path, fingerprint: str) -> None:
    if obj.get("fingerprint") != fingerprint:
        raise CheckpointError(
            f"{path}: this checkpoint belongs to another run (its config, vocabulary, seed or training "
            "sentences differ). Use a fresh run directory, delete the file, or set model.resume=false.")


def _finished_run(path: Path, model, vocab, config, fingerprint) -> TrainResult:
    obj = read_checkpoint(path)
    _check_fingerprint(obj, path, fingerprint)
    load_weights(model, obj["state_dict"], path)
    m = obj.get("metrics", {})
    history = tuple(EpochStats(**h) for h in obj.get("history", []))
    return TrainResult(model=model, vocab=vocab, config=config, history=history, best_epoch=int(m.get("best_epoch", 0)),
                       best_val_loss_nats=m.get("best_val_loss_nats"), stopped_early=bool(m.get("stopped_early")),
                       n_train_sentences=int(m.get("n_train_sentences", 0)),
                       n_val_sentences=int(m.get("n_val_sentences", 0)), train_seconds=float(m.get("train_seconds", 0.0)),
                       resumed_from_epoch=len(history), checkpoint_path=path)


def _train_loop(model, vocab: Vocabulary, config: NeuralConfig, *, seed: int, fingerprint: str,
                run_dir: Path | None, fit_ids, val_ids, ignore_ids, steps_per_epoch: int, total_steps: int,
                on_epoch_end) -> TrainResult:
    decay = [p for p in model.parameters() if p.dim() >= 2]
    no_decay = [p for p in model.parameters() if p.dim() < 2]
    optimizer = torch.optim.AdamW([{"params": decay, "weight_decay": config.weight_decay},
                                   {"params": no_decay, "weight_decay": 0.0}], lr=config.lr, betas=(0.9, 0.99))
    order_rng = torch.Generator().manual_seed(seed)
    device = next(model.parameters()).device
    amp_dtype = torch.float16 if device.type == "cuda" else torch.bfloat16
    scaler = torch.amp.GradScaler(device.type, enabled=config.amp and device.type == "cuda")
    history: list[EpochStats] = []
    best_loss: float | None = None
    best_epoch = 0
    best_state = None
    bad_epochs = 0
    step = 0
    elapsed_s = 0.0
    resumed_from = None
    last_path = run_dir / LAST_CHECKPOINT if run_dir is not None else None
    if last_path is not None and config.resume and last_path.exists():
        obj = read_checkpoint(last_path)
        _check_fingerprint(obj, last_path, fingerprint)
        load_weights(model, obj["state_dict"], last_path)
        try:
            optimizer.load_state_dict(obj["optimizer"])
            order_rng.set_state(obj["order_rng_state"])
            torch.set_rng_state(obj["torch_rng_state"])
            history = [EpochStats(**h) for h in obj["history"]]
            best_loss, best_epoch, bad_epochs, step = obj["best_loss"], obj["best_epoch"], obj["bad_epochs"], obj["step"]
            best_state = obj["best_state"]
            elapsed_s = float(obj["elapsed_s"])
        except (KeyError, TypeError, ValueError, RuntimeError) as exc:
            raise CheckpointError(f"{last_path}: the resume state is incomplete or corrupt ({exc}); delete it to "
                                  "train from scratch") from exc
        resumed_from = len(history)

    writer = _writer(run_dir)
    start_epoch = len(history)
    stopped_early = bool(history) and bool(val_ids) and bad_epochs >= config.patience > 0
    bar = tqdm(range(start_epoch, config.epochs), desc=config.kind if run_dir is None else f"{config.kind} {run_dir.name}", unit="epoch", initial=start_epoch,
               total=config.epochs, disable=not config.progress, leave=False)
    try:
        for epoch in bar:
            if stopped_early:
                break
            t0 = time.perf_counter()
            model.train()
            perm = torch.randperm(len(fit_ids), generator=order_rng).tolist()
            total_nats, n_targets = 0.0, 0
            lr = config.lr
            for b in range(0, len(perm), config.batch_size):
                inputs, targets = make_batch([fit_ids[i] for i in perm[b:b + config.batch_size]], vocab,
                                             ignore_ids=ignore_ids)
                inputs, targets = inputs.to(device), targets.to(device)
                lr = lr_at(step, total_steps, config)
                for group in optimizer.param_groups:
                    group["lr"] = lr
                with torch.autocast(device.type, dtype=amp_dtype, enabled=config.amp):
                    logits, _ = model(inputs)  # (B, T, V)
                loss_sum = F.cross_entropy(logits.float().reshape(-1, logits.shape[-1]), targets.reshape(-1),
                                           ignore_index=IGNORE_INDEX, reduction="sum")
                n_tok = int((targets != IGNORE_INDEX).sum())
                optimizer.zero_grad(set_to_none=True)
                scaler.scale(loss_sum / max(n_tok, 1)).backward()
                scaler.unscale_(optimizer)
                torch.nn.utils.clip_grad_norm_(model.parameters(), config.clip_grad_norm)
                scaler.step(optimizer)
                scaler.update()
                step += 1
                total_nats += float(loss_sum.detach())
                n_targets += n_tok
            train_loss = total_nats / max(n_targets, 1)
            val_loss = None
            if val_ids:
                nats, count = corpus_nll_nats(model, val_ids, vocab, batch_size=max(config.batch_size, 64),
                                              ignore_ids=ignore_ids)
                val_loss = nats / max(count, 1)
            seconds = time.perf_counter() - t0
            elapsed_s += seconds
            stats = EpochStats(epoch=epoch + 1, step=step, lr=lr, train_loss_nats=train_loss,
                               train_ppl=math.exp(train_loss), val_loss_nats=val_loss,
                               val_ppl=None if val_loss is None else math.exp(val_loss), seconds=seconds)
            history.append(stats)
            if val_loss is None or best_loss is None or val_loss < best_loss - 1e-9:
                best_loss, best_epoch, bad_epochs = val_loss, epoch + 1, 0
                best_state = {k: v.detach().clone() for k, v in model.state_dict().items()}
            else:
                bad_epochs += 1
            if val_ids and config.patience > 0 and bad_epochs >= config.patience:
                stopped_early = True
            _log_epoch(writer, stats)
            bar.set_postfix(train_ppl=f"{stats.train_ppl:.2f}",
                            val_ppl="-" if stats.val_ppl is None else f"{stats.val_ppl:.2f}")
            if last_path is not None:
                save_checkpoint(last_path, {
                    "kind": "last", "config": config.to_dict(), "vocab": list(vocab.tokens),
                    "fingerprint": fingerprint, "state_dict": _cpu(model.state_dict()),
                    "optimizer": optimizer.state_dict(), "order_rng_state": order_rng.get_state(),
                    "torch_rng_state": torch.get_rng_state(), "history": [h.to_dict() for h in history],
                    "best_loss": best_loss, "best_epoch": best_epoch, "bad_epochs": bad_epochs, "step": step,
                    "best_state": _cpu(best_state), "elapsed_s": elapsed_s})
            if on_epoch_end is not None:
                on_epoch_end(stats)
    finally:
        bar.close()
        if writer is not None:
            writer.flush()

    if best_state is not None:
        model.load_state_dict(best_state)
    model.eval()
    result = TrainResult(model=model, vocab=vocab, config=config, history=tuple(history), best_epoch=best_epoch,
                         best_val_loss_nats=best_loss, stopped_early=stopped_early,
                         n_train_sentences=len(fit_ids), n_val_sentences=len(val_ids), train_seconds=elapsed_s,
                         resumed_from_epoch=resumed_from)
    if run_dir is not None:
        final = run_dir / FINAL_CHECKPOINT
        save_checkpoint(final, {"kind": "final", "config": config.to_dict(), "vocab": list(vocab.tokens),
                                "fingerprint": fingerprint, "state_dict": _cpu(model.state_dict()),
                                "history": [h.to_dict() for h in history], "metrics": result.metrics(),
                                "seed": seed})
        result = dataclasses.replace(result, checkpoint_path=final)
    if writer is not None:
        _log_final(writer, result, seed)
        writer.close()
    return result


def _cpu(state):
    """A state dict with its tensors on the CPU (checkpoints load on any machine)."""
    return None if state is None else {k: v.detach().cpu() for k, v in state.items()}


def _writer(run_dir: Path | None):
    if run_dir is None:
        return None
    from torch.utils.tensorboard import SummaryWriter

    return SummaryWriter(log_dir=str(run_dir / TENSORBOARD_DIR))


def _log_epoch(writer, stats: EpochStats) -> None:
    if writer is None:
        return
    writer.add_scalar("train/loss", stats.train_loss_nats, stats.epoch)
    writer.add_scalar("train/ppl", stats.train_ppl, stats.epoch)
    writer.add_scalar("train/lr", stats.lr, stats.epoch)
    if stats.val_loss_nats is not None:
        writer.add_scalar("val/loss", stats.val_loss_nats, stats.epoch)
        writer.add_scalar("val/ppl", stats.val_ppl, stats.epoch)


def _log_final(writer, result: TrainResult, seed: int) -> None:
    # The final figures as plain scalars and the settings as text, not an HParams session: in a CV job
    # the HParams row is the job's (motionlm.study.jobs.log_to_tensorboard, all folds in one row, the
    # sweep's experiment summary naming the columns); a session per fold would add rows without the
    # CV metrics and an experiment summary of its own, and TensorBoard shows one summary per logdir.
    settings = {**result.config.to_dict(), "seed": seed}
    metrics = {"hparam/best_epoch": float(result.best_epoch), "hparam/epochs_run": float(len(result.history)),
               "hparam/final_train_ppl": float(result.history[-1].train_ppl) if result.history else math.nan}
    if result.best_val_loss_nats is not None:
        metrics["hparam/best_val_loss"] = float(result.best_val_loss_nats)
        metrics["hparam/best_val_ppl"] = float(result.best_val_ppl)
    for tag, value in metrics.items():
        writer.add_scalar(tag, value, global_step=len(result.history))
    writer.add_text("config", "\n".join(f"    {k}: {v}" for k, v in settings.items()), global_step=len(result.history))
    weights = result.model.embedding.weight.detach().float().cpu()  # (V, D): the tied embedding
    writer.add_embedding(weights, metadata=list(result.vocab.tokens), tag="token_embedding",
                         global_step=len(result.history))
