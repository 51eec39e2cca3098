"""How much a linear mixture gains over its components: n-gram + LSTM, 5-fold CV on the default corpus.

    python benchmarks/mixture_bench.py [--figure mix.png] [--json mix.json] [--quick]

Per fold (``corpus.folds(5)``, the reference rule: motion i in fold i % 5):
1. the n-gram (default 4-gram Witten-Bell, the Table II best) and the LSTM (conf/model/lstm.yaml)
   are trained on the fold's training motions and score its test motions;
2. the mixture weights are fitted by EM (``fit_mixture_weights``) on a held-out part of the
   TRAINING motions (every 5th one), with both models retrained on the other training motions
   only, so no weight ever sees the test fold nor text its models were trained on;
3. the mixture of the step-1 models with those weights scores the test motions.
Steps 1-3 are ``fit_scorer`` of a ``kind: mixture`` configuration (conf/model/mixture.yaml), the
same code a ``model=mixture`` sweep job runs.
All three use the fold's training vocabulary, so they count the same OOVs and their perplexities
share one denominator. Prints a Markdown table (pooled perplexity 10^(-sum L / sum denominators),
mean and sd over folds, each fold, the n-gram's weight); ``--figure`` draws it as bars with the
folds as points, ``--json`` writes every number. ``--quick``: 3 folds, at most 40 LSTM epochs.
Not collected by pytest; about a minute on 2 cores (most of it LSTM training).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time
from pathlib import Path

import yaml

from motionlm.lm.factory import fit_scorer
from motionlm.lm.scoring import perplexity

ROOT = Path(__file__).resolve().parents[1]
MODELS = ("ngram", "lstm", "mixture")


def model_cfg(kind: str, **over) -> dict:
    cfg = yaml.safe_load((ROOT / "conf" / "model" / f"{kind}.yaml").read_text())
    if kind != "ngram":
        cfg["progress"] = False
    cfg.update(over)
    return cfg


def run(n_folds: int, ngram_cfg: dict, lstm_cfg: dict, corpus_seed: int, heldout_every: int) -> dict:
    from motionlm.prepare import default_corpus

    corpus, _ = default_corpus(corpus_seed)
    sentences = corpus.token_lists()
    folds = []
    for fold in corpus.folds(n_folds):
        t0 = time.perf_counter()
        train = [sentences[i] for i in fold.train]
        test = [sentences[i] for i in fold.test]
        seed = fold.index
        # the app's own mixture (model=mixture): weights by EM on every heldout_every-th training
        # motion, scored by the components refitted without those motions; then the components
        # fitted on all training motions -- exactly what a sweep job of conf/model/mixture.yaml does
        mix = fit_scorer({"kind": "mixture", "components": {"ngram": ngram_cfg, "lstm": lstm_cfg}, "weights": "em",
                          "heldout_every": heldout_every}, train, seed=seed)
        ngram, lstm = mix.components
        info = mix.fit_summary
        fit = argparse.Namespace(weights=(info["mixture_weights"]["ngram"], info["mixture_weights"]["lstm"]),
                                 iterations=info["em_iterations"], ppl=[info["em_heldout_ppl"]])
        held = [s for j, s in enumerate(train) if j % heldout_every == heldout_every - 1]
        res = {name: perplexity(m, test) for name, m in zip(MODELS, (ngram, lstm, mix))}
        folds.append({
            "fold": fold.index, "n_train": len(train), "n_heldout": len(held), "n_test": len(test),
            "weights": list(fit.weights), "em_iterations": fit.iterations, "heldout_ppl": list(fit.ppl),
            "results": res, "seconds": time.perf_counter() - t0,
        })
        print(f"fold {fold.index}: " + ", ".join(f"{k} {v.ppl:.4f}" for k, v in res.items())
              + f"; weights (ngram, lstm) = ({fit.weights[0]:.3f}, {fit.weights[1]:.3f}), "
              f"{fit.iterations} EM steps; {folds[-1]['seconds']:.1f} s", flush=True)
    summary = {}
    for name in MODELS:
        pooled = folds[0]["results"][name]
        for f in folds[1:]:
            pooled = pooled + f["results"][name]
        per_fold = [f["results"][name].ppl for f in folds]
        summary[name] = {"pooled_ppl": pooled.ppl, "mean_ppl": statistics.mean(per_fold),
                         "sd_ppl": statistics.stdev(per_fold) if len(per_fold) > 1 else float("nan"),
                         "fold_ppl": per_fold, "pooled": pooled.to_dict()}
    return {"folds": folds, "summary": summary}


def markdown(out: dict, labels: dict) -> str:
    s = out["summary"]
    lines = ["| model | pooled ppl | mean ± sd over folds | folds | weight of the n-gram |", "|---|---:|---:|---|---:|"]
    for name in MODELS:
        r = s[name]
        w = ", ".join(f"{f['weights'][0]:.3f}" for f in out["folds"]) if name == "mixture" else ""
        lines.append(f"| {labels[name]} | {r['pooled_ppl']:.4f} | {r['mean_ppl']:.4f} ± {r['sd_ppl']:.2f} | "
                     + " ".join(f"{x:.3f}" for x in r["fold_ppl"]) + f" | {w} |")
    best = min(s["ngram"]["pooled_ppl"], s["lstm"]["pooled_ppl"])
    gain = 100.0 * (best - s["mixture"]["pooled_ppl"]) / best
    wins = sum(f["results"]["mixture"].ppl < min(f["results"]["ngram"].ppl, f["results"]["lstm"].ppl)
               for f in out["folds"])
    lines.append("")
    lines.append(f"Mixture vs the better component: pooled perplexity {abs(gain):.2f} % "
                 f"{'lower' if gain > 0 else 'higher'}; the mixture beats both components on {wins} of "
                 f"{len(out['folds'])} folds.")
    return "\n".join(lines)


def figure(out: dict, labels: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    s = out["summary"]
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    colors = ["#4C72B0", "#DD8452", "#55A868"]
    x = np.arange(len(MODELS))
    pooled = [s[m]["pooled_ppl"] for m in MODELS]
    ax.bar(x, pooled, color=colors, width=0.6, alpha=0.85, label="pooled over folds")
    n_f = len(out["folds"])
    offsets = np.linspace(-0.18, 0.18, n_f) if n_f > 1 else np.zeros(1)
    for i, m in enumerate(MODELS):
        ax.scatter(x[i] + offsets, s[m]["fold_ppl"], color="black", s=14, zorder=3,
                   label="one fold" if i == 0 else None)
    for k in range(n_f):  # the same fold across models
        ax.plot(x + offsets[k], [s[m]["fold_ppl"][k] for m in MODELS], color="gray", lw=0.6, alpha=0.5, zorder=2)
    for i, v in enumerate(pooled):
        ax.text(x[i], v * 0.5, f"pooled\n{v:.3f}", ha="center", va="center", fontsize=10, color="white",
                fontweight="bold")
    ax.set_xticks(x, [labels[m] for m in MODELS])
    ax.set_ylabel("test perplexity (SRILM rules)")
    ax.set_ylim(0, max(max(s[m]["fold_ppl"]) for m in MODELS) * 1.15)
    ax.set_title(f"{n_f}-fold CV, default corpus: mixture weights by EM on held-out training motions", fontsize=9)
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130)
    plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--folds", type=int, default=None, help="number of CV folds (default 5; --quick: 3)")
    ap.add_argument("--order", type=int, default=4)
    ap.add_argument("--smoothing", default="wb")
    ap.add_argument("--epochs", type=int, default=None, help="LSTM epochs (default conf/model/lstm.yaml; --quick: 40)")
    ap.add_argument("--corpus-seed", type=int, default=0)
    ap.add_argument("--heldout-every", type=int, default=5, help="every Nth training motion is held out for EM")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--figure", type=Path)
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()
    n_folds = args.folds or (3 if args.quick else 5)
    ngram_cfg = model_cfg("ngram", order=args.order, smoothing=args.smoothing)
    lstm_over = {}
    if args.epochs is not None or args.quick:
        lstm_over["epochs"] = args.epochs or 40
    lstm_cfg = model_cfg("lstm", **lstm_over)
    labels = {"ngram": f"{args.order}-gram {args.smoothing.upper()}", "lstm": f"LSTM (d={lstm_cfg['d_model']})",
              "mixture": "EM mixture"}
    print(f"# mixture benchmark: {platform.platform()}, {os.cpu_count()} CPUs, load {os.getloadavg()[0]:.2f}")
    t0 = time.perf_counter()
    out = run(n_folds, ngram_cfg, lstm_cfg, args.corpus_seed, args.heldout_every)
    wall = time.perf_counter() - t0
    print()
    print(markdown(out, labels))
    print(f"\n{wall:.1f} s wall")
    if args.figure:
        figure(out, labels, args.figure)
        print(f"figure: {args.figure}")
    if args.json:
        dump = {"config": {"folds": n_folds, "ngram": ngram_cfg, "lstm": lstm_cfg, "corpus_seed": args.corpus_seed,
                           "heldout_every": args.heldout_every}, "wall_seconds": wall, "summary": out["summary"],
                "folds": [{**{k: v for k, v in f.items() if k != "results"},
                           "results": {k: r.to_dict() for k, r in f["results"].items()}} for f in out["folds"]]}
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(dump, indent=2))
        print(f"json: {args.json}")


if __name__ == "__main__":
    main()
