"""Neural pose LM benchmark: training time per CV fold (default sizes) and logprobs throughput.

    python benchmarks/neural_bench.py [--corpus default|PATH] [--folds 5] [--seeds 0 1 2] [--devices-only]

Prints, for conf/model/lstm.yaml and conf/model/transformer.yaml: seconds per fold (5-fold CV),
epochs run, pooled CV perplexity; then ``logprobs`` rows per second at batch 1 and batch 64,
cold (every state new: one network step per call, from the cached parent) and warm (states
already cached), next to the n-gram scorer's (motionlm.lm.ngram.estimate, order 2 and 3) in
the same run; last, per device (the CPU, and CUDA where torch sees a GPU) and precision (float32,
mixed), the training time of fold 0 and the logprobs throughput of its model, side by side.
Not collected by pytest; prints the machine load so the figures can be judged.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import tempfile
import time
from pathlib import Path

import torch

from motionlm.corpus import PoseCorpus
from motionlm.lm.crossval import cross_validate
from motionlm.lm.neural import fit_from_config
from motionlm.lm.scoring import perplexity
from motionlm.study.jobs import CVSettings, run_cv_job

ROOT = Path(__file__).resolve().parents[1]
SHAPEPOSE = ROOT.parent / "shared" / "reference" / "srilm" / "corpora" / "shapepose.txt"


def load_corpus(spec: str, seed: int) -> tuple[PoseCorpus, str]:
    if spec == "default":
        try:
            from motionlm.prepare import default_corpus

            return default_corpus(seed)[0], f"default synthetic corpus (seed {seed})"
        except ImportError:
            spec = str(SHAPEPOSE)
            print("motionlm.prepare is not importable yet: using the SRILM reference corpus")
    return PoseCorpus.from_srilm_text(spec) if not spec.endswith(".json") else PoseCorpus.from_json(spec), spec


def model_cfg(kind: str) -> dict:
    """The defaults of conf/model/<kind>.yaml: its schema's (the file holds no values of its own)."""
    from motionlm.lm.neural.config import LSTMConfig, TransformerConfig

    cfg = (LSTMConfig() if kind == "lstm" else TransformerConfig()).to_dict()
    cfg["progress"] = False
    return cfg


def throughput(scorer, sentences, batch: int) -> tuple[float, int]:
    """Rows per second of scorer.logprobs over the sentences in lockstep groups of ``batch``."""
    vocab = scorer.vocab
    n_rows = 0
    t0 = time.perf_counter()
    for start in range(0, len(sentences), batch):
        group = [[vocab.get(t, vocab.unk_id) for t in s] + [vocab.eos_id] for s in sentences[start:start + batch]]
        states = [scorer.initial_state() for _ in group]
        for pos in range(max(len(g) for g in group)):
            active = [i for i, g in enumerate(group) if pos < len(g)]
            scorer.logprobs([states[i] for i in active])
            n_rows += len(active)
            for i in active:
                if pos + 1 < len(group[i]):
                    states[i] = scorer.advance(states[i], group[i][pos])
    return n_rows / (time.perf_counter() - t0), n_rows


def ngram_grid(corpus: PoseCorpus, n_folds: int) -> list:
    """(label, CVResult or None when a fold failed) for orders 1-6 x gt/wb/kn/ukn x backoff/interpolated."""
    try:
        from motionlm.lm.ngram import estimate
    except ImportError as exc:
        print(f"(n-gram engine not importable yet: {exc})")
        return []
    rows = []
    for order in range(1, 7):
        for smoothing in ("gt", "wb", "kn", "ukn"):
            for interpolate in (False, True):
                if interpolate and smoothing == "gt":
                    continue
                fit = lambda tr, f: estimate(tr, order=order, smoothing=smoothing, interpolate=interpolate)
                cv = cross_validate(corpus, fit, n_folds=n_folds)
                label = f"o{order} {smoothing}{'int' if interpolate else ''}"
                rows.append((label, cv if cv.status == "ok" else None))
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--corpus", default="default")
    ap.add_argument("--folds", type=int, default=5)
    ap.add_argument("--seeds", type=int, nargs="+", default=[0], help="training seeds (spread over seeds)")
    ap.add_argument("--devices-only", action="store_true", help="only the CPU-vs-GPU section")
    args = ap.parse_args()
    args.seed = args.seeds[0]
    corpus, source = load_corpus(args.corpus, 0)
    print(f"corpus: {source}: {len(corpus)} motions, {corpus.n_tokens} tokens, {len(corpus.vocabulary())} types")
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"load average {os.getloadavg()[0]:.2f} at start; torch {torch.__version__}")

    if args.devices_only:
        device_section(corpus, args)
        return

    print(f"\n== training: {args.folds}-fold CV, default sizes (conf/model/*.yaml), seeds {args.seeds} ==")
    print(f"{'model':12s} {'seed':>4s} {'s/fold mean':>11s} {'min':>6s} {'max':>6s} {'epochs per fold':>22s} "
          f"{'pooled ppl':>10s} {'fold ppl mean+-sd':>18s}")
    trained = {}
    pooled_by_kind: dict[str, list[float]] = {}
    for kind in ("lstm", "transformer"):
        cfg = model_cfg(kind)
        for seed in args.seeds:
            with tempfile.TemporaryDirectory() as run_dir:  # the train app's job (checkpoints per fold)
                cv = run_cv_job(corpus, cfg, run_dir=run_dir, cv=CVSettings(n_folds=args.folds, seed=seed),
                                tensorboard=False).metrics
            secs = [f["train_seconds"] for f in cv["folds"]]
            epochs = [f["epochs_run"] for f in cv["folds"]]
            pooled_by_kind.setdefault(kind, []).append(cv["pooled"]["ppl"])
            print(f"{kind:12s} {seed:4d} {sum(secs) / len(secs):11.2f} {min(secs):6.2f} {max(secs):6.2f} "
                  f"{str(epochs):>22s} {cv['pooled']['ppl']:10.3f} {cv['mean_ppl']:10.3f} +- {cv['std_ppl']:5.3f}")
        trained[kind] = cfg
    ngram_rows = ngram_grid(corpus, args.folds)
    print(f"\n== CV perplexity, {args.folds} folds (SRILM rule: fold k = motions i with i % {args.folds} == k) ==")
    for kind, vals in pooled_by_kind.items():
        sd = statistics.stdev(vals) if len(vals) > 1 else float("nan")
        print(f"{kind:24s} pooled ppl {statistics.mean(vals):7.3f} +- {sd:5.3f} over seeds {args.seeds}")
    if ngram_rows:
        ok = [r for r in ngram_rows if r[1] is not None]
        best = min(ok, key=lambda r: r[1].pooled.ppl)
        uni = [r for r in ok if r[0].startswith("o1 ")]
        for label, cv in [best] + uni[:1]:
            print(f"ngram {label:18s} pooled ppl {cv.pooled.ppl:7.3f}   (fold ppl {cv.mean_ppl:.3f} +- {cv.std_ppl:.3f}, "
                  f"{cv.pooled.oovs} OOVs)")
        failed = [r[0] for r in ngram_rows if r[1] is None]
        print(f"({len(ok)} n-gram configurations estimated on every fold; {len(failed)} failed on a fold: {failed})")

    print(f"\n== logprobs throughput (rows/s), fold 0 model, scoring its {args.folds}-fold test sentences ==")
    fold = corpus.folds(args.folds)[0]
    sents = corpus.token_lists()
    train = [sents[i] for i in fold.train]
    test = [sents[i] for i in fold.test]
    test = (test * (1 + 2000 // max(1, sum(len(s) + 1 for s in test))))  # at least ~2000 rows per measurement
    scorers = {}
    for kind, cfg in trained.items():
        scorers[kind] = lambda cfg=cfg: fit_from_config(cfg, train, seed=args.seed, run_dir=None)
    try:
        from motionlm.lm.ngram import estimate

        for order in (2, 3):
            scorers[f"ngram o{order} wb"] = lambda order=order: estimate(train, order=order, smoothing="wb")
    except ImportError as exc:
        print(f"(n-gram scorer not importable yet: {exc}; its columns are missing)")
    print(f"{'scorer':14s} {'batch 1 cold':>13s} {'batch 1 warm':>13s} {'batch 64 cold':>14s} {'batch 64 warm':>14s} "
          f"{'whole sentences':>16s}")
    for name, make in scorers.items():
        base = make()
        cells = []
        for batch in (1, 64):
            scorer = base
            if hasattr(base, "clear_cache"):
                base.clear_cache()
            cold, _ = throughput(scorer, test, batch)
            warm, _ = throughput(scorer, test, batch)
            cells += [cold, warm]
        whole = float("nan")
        if hasattr(base, "sentence_log10_probs"):  # the path perplexity() takes: whole sentences at once
            seqs = [[base.vocab.get(t, base.vocab.unk_id) for t in x] + [base.vocab.eos_id] for x in test]
            t0 = time.perf_counter()
            base.sentence_log10_probs(seqs)
            whole = sum(map(len, seqs)) / (time.perf_counter() - t0)
        print(f"{name:14s} {cells[0]:13.0f} {cells[1]:13.0f} {cells[2]:14.0f} {cells[3]:14.0f} {whole:16.0f}")
        # sanity: the same tokens are scored by every model
        r = perplexity(base, [sents[i] for i in fold.test])
        print(f"{'':14s} fold-0 test: ppl {r.ppl:.3f}, {r.oovs} OOVs, denominator {r.denominator}")
    device_section(corpus, args)
    print(f"\nload average at end {os.getloadavg()[0]:.2f}")


def device_section(corpus: PoseCorpus, args) -> None:
    """Fold 0 trained and scored per device (cpu; cuda where available) and precision (amp off/on)."""
    devices = ["cpu"] + (["cuda"] if torch.cuda.is_available() else [])
    gpu = torch.cuda.get_device_name(0) if torch.cuda.is_available() else "none (torch.cuda.is_available() is False)"
    print(f"\n== devices: fold 0 of {args.folds}, seed {args.seed}; GPU: {gpu} ==")
    fold = corpus.folds(args.folds)[0]
    sents = corpus.token_lists()
    train = [sents[i] for i in fold.train]
    test = [sents[i] for i in fold.test]
    print(f"{'model':12s} {'device':6s} {'amp':>5s} {'train s':>8s} {'epochs':>6s} {'test ppl':>9s} "
          f"{'rows/s b64 cold':>16s} {'whole-sentence tok/s':>21s}")
    base_time: dict[str, float] = {}
    for kind in ("lstm", "transformer"):
        for device in devices:
            for amp in (False, True):
                cfg = {**model_cfg(kind), "device": device, "amp": amp}
                t0 = time.perf_counter()
                scorer = fit_from_config(cfg, train, seed=args.seed, run_dir=None)
                secs = time.perf_counter() - t0
                epochs = scorer.fit_summary["epochs_run"]
                ppl = perplexity(scorer, test).ppl
                cold, _ = throughput(scorer, test, 64)
                seqs = [[scorer.vocab.get(t, scorer.vocab.unk_id) for t in x] + [scorer.vocab.eos_id] for x in test]
                t0 = time.perf_counter()
                scorer.sentence_log10_probs(seqs)
                whole = sum(map(len, seqs)) / (time.perf_counter() - t0)
                base = base_time.setdefault(kind, secs)
                print(f"{kind:12s} {device:6s} {str(amp):>5s} {secs:8.2f} {epochs:6d} {ppl:9.3f} {cold:16.0f} "
                      f"{whole:21.0f}   ({secs / base:.2f}x the cpu float32 time)")


if __name__ == "__main__":
    main()
