"""Planner benchmark on the paper's three tasks, side by side in one run.

    python benchmarks/plan_bench.py [--repeats 20] [--seed 0] [--exhaustive-s 20] [--skip-neural]

Model: the 5-gram Witten-Bell n-gram (conf/model/ngram.yaml) of the default corpus
(motionlm.prepare.default_corpus). Prints, per task: best_first (Algorithm 1, pruned) and astar
iterations and times with their ratios, the exhaustive optimum's score beside astar's, astar plans
per second (heuristic cached: computed once per Problem, kept in its ``heuristics``) and the cold
time (heuristic included: a fresh Problem); A* under the context-1, 2 and 4 bounds must give the same optimum. Then beam with the n-gram against beam with an LSTM scorer (same width, same heuristic).
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import sys
import time


def _time(fn, repeats: int) -> tuple[float, object]:
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--exhaustive-s", type=float, default=20.0,
                    help="time budget of the unpruned (merged) best-first reference per task; 0 skips it")
    ap.add_argument("--skip-neural", action="store_true")
    args = ap.parse_args(argv)

    from motionlm.planning import Problem, TranslationModel, astar, beam, best_first, paper_task, validate

    try:
        from motionlm.lm.factory import fit_scorer
        from motionlm.prepare import default_corpus
        import motionlm.lm.ngram  # noqa: F401
    except ImportError as exc:
        print(f"plan_bench: not available yet ({exc}); needs motionlm.prepare and motionlm.lm.ngram")
        return 0

    t0 = time.perf_counter()
    corpus, catalogue = default_corpus(args.seed)
    t_corpus = time.perf_counter() - t0
    reps = catalogue.representatives_
    t0 = time.perf_counter()
    lm = fit_scorer({"kind": "ngram", "order": 5, "smoothing": "wb", "interpolate": False, "cutoffs": "default"},
                    corpus.token_lists())
    t_lm = time.perf_counter() - t0
    tm = TranslationModel().fit(corpus)
    print(f"default corpus: {len(corpus)} motions, {corpus.n_tokens} tokens, {len(corpus.vocabulary())} shape poses "
          f"({t_corpus:.1f} s); 5-gram WB fitted in {t_lm:.2f} s; {len(tm.observed_)} transitions")
    tasks = [dataclasses.replace(paper_task(n), start_token="neutral", end_token="neutral").resolve_neutral(reps)
             for n in (1, 2, 3)]
    print(f"start/end pose (neutral, feet side by side): {tasks[0].start_token}\n")
    paper_iters = {"paper_task1": 5171, "paper_task2": 7046, "paper_task3": 14052}
    hdr = (f"{'task':12} {'paper it':>8} {'bf it':>7} {'bf ms':>8} {'A* it':>6} {'A* ms':>7} {'it x':>6} "
           f"{'time x':>7} {'A* cold ms':>10} {'plans/s':>8} {'A* score':>9} {'exhaust.':>9} {'bf score':>9}")
    print(hdr)
    print("-" * len(hdr))
    ok = True
    for task in tasks:
        problem = Problem(task, lm, tm)  # a fresh problem: no heuristic built yet
        t0 = time.perf_counter()
        a_cold = astar(problem)
        cold = time.perf_counter() - t0
        t_bf, bf = _time(lambda: best_first(problem), max(3, args.repeats // 4))
        t_a, a = _time(lambda: astar(problem), args.repeats)
        for p in (bf, a, a_cold):
            errs = validate(p, task, translation=tm, scorer=lm)
            if errs:
                ok = False
                print(f"INVALID plan for {task.name}: {errs[:3]}")
        ex = "skipped"
        if args.exhaustive_s > 0:
            try:
                e = best_first(problem, prune_period=0, merge_states=True, max_iterations=100_000_000,
                               time_limit_s=args.exhaustive_s)
                ex = f"{e.score:.4f}"
                if abs(e.score - a.score) > 1e-9:
                    ok = False
                    ex += "!"
            except Exception as exc:  # noqa: BLE001 - reported
                ex = f"({getattr(exc, 'reason', type(exc).__name__)})"
        agree = {ctx: astar(problem, context=ctx).score for ctx in (1, 2, 4)}
        if max(abs(v - a.score) for v in agree.values()) > 1e-9:
            ok = False
            print(f"A* bounds disagree on {task.name}: {agree} vs {a.score}")
        print(f"{task.name:12} {paper_iters[task.name]:8d} {bf.stats.iterations:7d} {t_bf * 1e3:8.1f} "
              f"{a.stats.iterations:6d} {t_a * 1e3:7.2f} {bf.stats.iterations / a.stats.iterations:6.1f} "
              f"{t_bf / t_a:7.1f} {cold * 1e3:10.1f} {1.0 / t_a:8.1f} {a.score:9.4f} {ex:>9} {bf.score:9.4f}")

    print("\nbeam (width 16, heuristic=penalty for both models; one batched logprobs call per step)")
    neural = None
    if args.skip_neural:
        print("neural scorer: skipped")
    else:
        try:
            import motionlm.lm.neural  # noqa: F401

            t0 = time.perf_counter()
            neural = fit_scorer({"kind": "lstm", "d_model": 64, "epochs": 8, "progress": False, "num_threads": 1},
                                corpus.token_lists(), seed=args.seed)
            print(f"LSTM fitted in {time.perf_counter() - t0:.1f} s")
        except Exception as exc:  # noqa: BLE001 - the neural models may not exist yet
            print(f"neural scorer: not available ({type(exc).__name__}: {exc})")
    print(f"{'task':12} {'ngram ms':>9} {'ngram score':>11} {'ngram+lm-h ms':>13} {'lstm ms':>9} {'lstm score':>10} "
          f"{'lstm/ngram':>10}")
    for task in tasks:
        pn = Problem(task, lm, tm)
        t_n, bn = _time(lambda: beam(pn, width=16, heuristic="penalty"), 5)
        t_nl, _ = _time(lambda: beam(pn, width=16, heuristic="auto"), 5)
        row = f"{task.name:12} {t_n * 1e3:9.1f} {bn.score:11.4f} {t_nl * 1e3:13.1f}"
        if neural is not None:
            try:
                pl = Problem(task, neural, tm)
                t_l, bl = _time(lambda: beam(pl, width=16, heuristic="penalty"), 3)
                errs = validate(bl, task, translation=tm, scorer=neural, tol=1e-4)
                row += f" {t_l * 1e3:9.1f} {bl.score:10.4f} {t_l / t_n:10.1f}" + (" INVALID" if errs else "")
            except Exception as exc:  # noqa: BLE001
                row += f" failed: {type(exc).__name__}: {str(exc)[:80]}"
        else:
            row += f" {'not available':>9}"
        print(row)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
