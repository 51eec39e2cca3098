"""Prepare-stage timing: generation, segmentation, catalogue fit + tokenising, writing outputs.

    python benchmarks/prepare_bench.py              (the default 140-motion corpus, seed 0)
    python benchmarks/prepare_bench.py --sizes 140 700 --repeat 3

Prints per-stage seconds and frames per second side by side, and the whole prepare time against
the issue's budget (under 60 s on the project's 2-core machine). Not collected by pytest.
"""

from __future__ import annotations

import argparse
import os
import platform
import tempfile
import time

from motionlm.motion.synthetic import SyntheticConfig, generate_motions
from motionlm.pipeline.prepare import run_prepare
from motionlm.prepare import SegmentationSettings, build_corpus, corpus_summary, segment_and_sample

BUDGET_S = 60.0


def stage_times(n_motions: int, seed: int) -> dict[str, float]:
    import dataclasses
    import math

    cfg = SyntheticConfig()
    cfg = dataclasses.replace(cfg, trials_per_task=math.ceil(n_motions / len(cfg.tasks)))
    settings = SegmentationSettings()
    t0 = time.perf_counter()
    motions = [m for _, m in zip(range(n_motions), generate_motions(cfg, seed=seed))]
    t1 = time.perf_counter()
    segmented = [segment_and_sample(m, settings)[1] for m in motions]
    t2 = time.perf_counter()
    corpus, _ = build_corpus(segmented, settings.new_catalogue())
    t3 = time.perf_counter()
    frames = sum(m.n_frames for m in motions)
    s = corpus_summary(corpus)
    return {"motions": len(motions), "frames": frames, "generate_s": t1 - t0, "segment_s": t2 - t1,
            "catalogue_tokens_s": t3 - t2, "support_poses": s["support_poses"], "shape_poses": s["shape_poses"]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[140])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    print(f"python {platform.python_version()} on {platform.machine()}, {os.cpu_count()} cores; best of {args.repeat}")
    print(f"{'motions':>8} {'frames':>8} | {'generate s':>10} {'frames/s':>9} | {'segment s':>9} {'frames/s':>9} | "
          f"{'catalogue s':>11} | {'poses':>6} {'tokens':>6}")
    for n in args.sizes:
        best = min((stage_times(n, args.seed) for _ in range(args.repeat)),
                   key=lambda r: r["generate_s"] + r["segment_s"] + r["catalogue_tokens_s"])
        print(f"{best['motions']:>8} {best['frames']:>8} | {best['generate_s']:>10.2f} {best['frames'] / best['generate_s']:>9.0f} | "
              f"{best['segment_s']:>9.2f} {best['frames'] / best['segment_s']:>9.0f} | {best['catalogue_tokens_s']:>11.2f} | "
              f"{best['support_poses']:>6} {best['shape_poses']:>6}")
    # the whole job as experiments/prepare.py runs it (outputs and figures included)
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        res = run_prepare({"seed": args.seed}, tmp, progress=False)
        total = time.perf_counter() - t0
    t = res.timings_s
    print(f"run_prepare (default corpus, all outputs): total {total:.2f} s = generate {t['load_s']:.2f} + segment "
          f"{t['segment_s']:.2f} + catalogue/tokens {t['catalogue_and_tokens_s']:.2f} + write/figures {t['write_s']:.2f}; "
          f"budget {BUDGET_S:.0f} s -> {total / BUDGET_S:.1%} of it ({BUDGET_S / total:.0f}x headroom)")


if __name__ == "__main__":
    main()
