"""The slip limit (``Task.max_slip_m``) against the closed loop: plan, synthesise, resegment.

    python benchmarks/slip_bench.py [--slip none,0.1,0.2,0.25,0.3] [--random 50] [--hand-hold-m 1.5] [--seed 0]

Model: the 5-gram Witten-Bell n-gram (conf/model/ngram.yaml) of the default corpus
(motionlm.prepare.default_corpus(seed)), the catalogue's representatives and skeletons, A*. Per
limit (``none``: the paper's constraints only): the three paper tasks' score, poses, A* time (cold:
the bound included) and token accuracy of the synthesised motion read back
(:func:`motionlm.synthesis.closed_loop`), then ``--random`` random feasible tasks (the random-task
test's generator, seed 2: 2-7 m, each hand a window with probability 0.6, hand holds
``--hand-hold-m``): the pooled token accuracy, the plans whose support poses differ, the worst
plan. The table of docs/planning.md ("Plans the body can execute") comes from this script.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--slip", default="none,0.1,0.2,0.25,0.3", help="comma-separated limits in m, 'none' for no limit")
    ap.add_argument("--random", type=int, default=50, help="random feasible tasks per limit (0: the paper tasks only)")
    ap.add_argument("--hand-hold-m", type=float, default=1.5, help="max_hold_m of both hands on the random tasks")
    ap.add_argument("--seed", type=int, default=0, help="the default corpus's seed")
    args = ap.parse_args(argv)
    import numpy as np

    from motionlm.errors import NoPlanFound
    from motionlm.lm.factory import fit_scorer
    from motionlm.planning import ContactWindow, Task, TranslationModel, paper_task, plan
    from motionlm.prepare import default_corpus
    from motionlm.synthesis import closed_loop, edit_distance, support_durations_s, synthesise_plan

    corpus, cat = default_corpus(args.seed)
    lm = fit_scorer({"kind": "ngram", "order": 5, "smoothing": "wb", "interpolate": False, "cutoffs": "default"},
                    corpus.token_lists())
    tm = TranslationModel().fit(corpus)
    dur = support_durations_s(corpus)
    reps, skels = cat.representatives_, cat.skeletons_

    def loop(task: Task):
        t0 = time.perf_counter()
        p = plan(task, lm, tm, representatives=reps, skeletons=skels)
        dt = time.perf_counter() - t0
        motion = synthesise_plan(p, task, translation=tm, representatives=reps, durations_s=dur, skeletons=skels)
        return p, dt, closed_loop(motion, cat, p.tokens)

    for raw in args.slip.split(","):
        slip = None if raw.strip() == "none" else float(raw)
        for n in (1, 2, 3):
            task = dataclasses.replace(paper_task(n, reps), max_slip_m=slip)
            try:
                p, dt, out = loop(task)
            except NoPlanFound as exc:
                print(f"slip {slip}: paper_task{n}: no plan ({exc.reason})")
                continue
            print(f"slip {slip}: paper_task{n}: score {p.score:.4f}, {len(p.tokens)} poses, A* {dt:.2f} s, token "
                  f"accuracy {out['token_accuracy']:.3f}, support poses {'exact' if out['support_exact'] else 'DIFFER'}")
        if args.random <= 0:
            continue
        rng = np.random.default_rng(2)
        errors = poses = planned = inexact = 0
        worst = 1.0
        while planned < args.random:
            dist = float(rng.uniform(2.0, 7.0))
            hands = {limb: (float(rng.uniform(0.3, max(0.4, dist - 1.5))), float(rng.uniform(0.8, 2.5)))
                     for limb in ("LH", "RH") if rng.random() < 0.6}
            wins = tuple(ContactWindow(limb, a, min(dist, a + length)) for limb, (a, length) in hands.items())
            task = Task(distance_m=dist, windows=wins, max_hold_m={"LH": args.hand_hold_m, "RH": args.hand_hold_m},
                        start_token="neutral", end_token="neutral", name="random", max_slip_m=slip).resolve_neutral(reps)
            try:
                p, _, out = loop(task)
            except NoPlanFound:
                continue
            planned += 1
            errors += edit_distance(p.tokens, out["resegmented_tokens"])
            poses += len(p.tokens)
            inexact += not out["support_exact"]
            worst = min(worst, out["token_accuracy"])
        print(f"slip {slip}: {planned} random tasks (hand holds {args.hand_hold_m} m): pooled token accuracy "
              f"{1 - errors / poses:.4f} ({errors}/{poses}), support poses differ in {inexact}, worst {worst:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
