"""The size / perplexity trade-off of SRILM-style relative-entropy pruning (motionlm.lm.ngram.prune).

    python benchmarks/prune_bench.py                      # default corpus + 1M-token Zipfian text
    python benchmarks/prune_bench.py --quick              # the Zipfian text at 200k tokens
    python benchmarks/prune_bench.py --json out.json --figure out.png

For every threshold (0 = unpruned, then 1e-7 ... 1e-3 by default) a 3-gram modified Kneser-Ney
backoff model (``ngram-count -order 3 -kndiscount``, SRILM's default cutoffs) is pruned with
``prune(lm, threshold)`` (``-prune T``, ``-minprune 2``) and the table gives the n-gram counts per
order, their total, the held-out perplexity (SRILM's ``ppl``, ``</s>`` included, OOVs excluded) and
the seconds the pruning took:

(a) the project's default corpus (``motionlm.prepare.default_corpus(0)``, 140 synthetic motions),
    fold 0 of ``PoseCorpus.folds(5)``: trained on the other four folds, tested on fold 0;
(b) a Zipfian first-order Markov text (``generate_corpus`` of benchmarks/ngram_bench.py, 20k word
    types): 1M training tokens (``--quick``: 200k) and a tenth as many held-out tokens from the
    same stream.

The model is scored in memory (SRILM's ``ngram -ppl`` reads the written file back: the same
figures up to the ``%.7g`` rounding). ``--figure`` plots total n-grams (log x) against perplexity.
Not collected by pytest.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from ngram_bench import generate_corpus  # noqa: E402  (the shared synthetic-text generator)

from motionlm.lm.ngram import estimate  # noqa: E402
from motionlm.lm.ngram.prune import prune  # noqa: E402
from motionlm.lm.scoring import perplexity  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SHAPEPOSE = ROOT.parent / "shared" / "reference" / "srilm" / "corpora" / "shapepose.txt"
THRESHOLDS = (0.0, 1e-7, 1e-6, 1e-5, 1e-4, 1e-3)


def default_split(seed: int = 0) -> tuple[list, list, str]:
    """(train, test, description): fold 0 of the default corpus's 5 folds."""
    try:
        from motionlm.prepare import default_corpus

        corpus = default_corpus(seed)[0]
        what = f"default synthetic corpus (seed {seed}, {len(corpus)} motions), fold 0 of 5"
    except ImportError:
        from motionlm.corpus import PoseCorpus

        corpus = PoseCorpus.from_srilm_text(SHAPEPOSE)
        what = f"{SHAPEPOSE.name} (motionlm.prepare not importable), fold 0 of 5"
    fold = corpus.folds(5)[0]
    return corpus.subset(fold.train).token_lists(), corpus.subset(fold.test).token_lists(), what


def zipf_split(n_train: int) -> tuple[list, list, str]:
    """(train, test, description): the first ~n_train tokens of sentences, then ~n_train/10 more."""
    sents = generate_corpus(n_train + n_train // 10)
    total, cut = 0, len(sents)
    for i, s in enumerate(sents):
        total += len(s)
        if total >= n_train:
            cut = i + 1
            break
    train, test = sents[:cut], sents[cut:]
    return train, test, f"Zipfian Markov text, {sum(map(len, train)):,} training / {sum(map(len, test)):,} test tokens"


def sweep(train, test, thresholds, *, order: int, smoothing: str) -> dict:
    t = time.perf_counter()
    lm = estimate(train, order=order, smoothing=smoothing)
    est_s = time.perf_counter() - t
    rows = []
    for thr in thresholds:
        t = time.perf_counter()
        pruned = prune(lm, thr)
        prune_s = time.perf_counter() - t
        res = perplexity(pruned, test)
        counts = pruned.ngram_counts()
        rows.append({"threshold": thr, "counts": {str(k): v for k, v in counts.items()},
                     "total": int(sum(counts.values())), "ppl": float(res.ppl), "ppl1": float(res.ppl1),
                     "logprob": float(res.logprob), "oovs": int(res.oovs), "prune_s": prune_s})
    return {"train_tokens": int(sum(map(len, train))), "test_tokens": int(sum(map(len, test))),
            "estimate_s": est_s, "rows": rows}


def table(name: str, what: str, res: dict, order: int) -> str:
    head = ["threshold"] + [f"{k}-grams" for k in range(1, order + 1)] + ["total", "kept", "ppl", "Δppl", "prune s"]
    out = [f"### {name}: {what}", "",
           f"estimation {res['estimate_s']:.3f} s; {res['test_tokens']:,} test tokens, {res['rows'][0]['oovs']} OOVs", "",
           "| " + " | ".join(head) + " |", "|" + "|".join("---:" for _ in head) + "|"]
    base = res["rows"][0]
    for r in res["rows"]:
        cells = [f"{r['threshold']:g}"] + [f"{r['counts'][str(k)]:,}" for k in range(1, order + 1)]
        cells += [f"{r['total']:,}", f"{100 * r['total'] / base['total']:.1f}%", f"{r['ppl']:.3f}",
                  f"{100 * (r['ppl'] / base['ppl'] - 1):+.2f}%", f"{r['prune_s']:.3f}"]
        out.append("| " + " | ".join(cells) + " |")
    return "\n".join(out)


def figure(results: dict, path: str) -> None:
    import matplotlib
    import matplotlib.ticker

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(results), figsize=(5.5 * len(results), 4.2), squeeze=False)
    for ax, (name, res) in zip(axes[0], results.items()):
        xs = [r["total"] for r in res["rows"]]
        ys = [r["ppl"] for r in res["rows"]]
        ax.plot(xs, ys, "o-")
        # label each threshold; points closer than ~4% in x (nearly nothing pruned) share one label,
        # and labels close together in x are stacked upwards
        groups: list[tuple[list[str], float, float]] = []
        for r, x, y in zip(res["rows"], xs, ys):
            if groups and abs(x - groups[-1][1]) / max(x, groups[-1][1]) < 0.04:
                groups[-1][0].append(f"{r['threshold']:g}")
            else:
                groups.append(([f"{r['threshold']:g}"], x, y))
        lift, prev_x = 0, None
        for names, gx, gy in reversed(groups):  # left-aligned labels run into their right neighbour's
            lift = lift + 12 if prev_x is not None and abs(gx - prev_x) / max(gx, prev_x) < 0.45 else 0
            ax.annotate("T = " + ", ".join(names), (gx, gy), textcoords="offset points", xytext=(6, 6 + lift),
                        fontsize=8, ha="left")
            prev_x = gx
        ax.margins(x=0.08, y=0.12)
        ax.set_xscale("log")
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_xlabel("n-grams in the model (all orders)")
        ax.set_ylabel("test perplexity")
        ax.set_title(f"{name}: {res['train_tokens']:,} training tokens")
        ax.grid(True, which="both", alpha=0.3)
    fig.suptitle("Relative-entropy pruning (SRILM -prune), 3-gram KN backoff")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="the Zipfian text at 200k training tokens instead of 1M")
    ap.add_argument("--tokens", type=int, default=None, help="training tokens of the Zipfian text (overrides --quick)")
    ap.add_argument("--thresholds", type=float, nargs="+", default=list(THRESHOLDS))
    ap.add_argument("--order", type=int, default=3)
    ap.add_argument("--smoothing", default="kn", help="gt | wb | kn | ukn (default kn: -kndiscount)")
    ap.add_argument("--json", metavar="PATH", help="write the figures as JSON")
    ap.add_argument("--figure", metavar="PATH", help="plot n-grams (log x) against perplexity (matplotlib)")
    args = ap.parse_args(argv)
    n_zipf = args.tokens or (200_000 if args.quick else 1_000_000)
    print(f"# prune_bench: {platform.python_implementation()} {platform.python_version()}, "
          f"{platform.machine()}, {os.cpu_count()} CPUs, load {os.getloadavg()[0]:.2f}")
    print(f"order {args.order}, smoothing {args.smoothing}, -minprune 2\n")
    results, whats = {}, {}
    t0 = time.perf_counter()
    for name, make in (("default", default_split), ("zipf", lambda: zipf_split(n_zipf))):
        train, test, what = make()
        results[name] = sweep(train, test, args.thresholds, order=args.order, smoothing=args.smoothing)
        results[name]["corpus"] = whats[name] = what
        print(table(name, what, results[name], args.order))
        print()
    print(f"total {time.perf_counter() - t0:.1f} s")
    if args.json:
        Path(args.json).write_text(json.dumps({"order": args.order, "smoothing": args.smoothing, "results": results}, indent=2))
        print(f"wrote {args.json}")
    if args.figure:
        figure(results, args.figure)
        print(f"wrote {args.figure}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
