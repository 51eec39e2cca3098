"""Planner benchmark on the paper's three tasks, side by side in one run.

    python benchmarks/plan_bench.py [--repeats 20] [--cold-repeats 3] [--seed 0] [--exhaustive-s 20]
                                    [--skip-neural] [--long 6,12,24,48] [--long-s 30] [--long-context 3]
                                    [--long-cell-m 0.01] [--json PATH]

Model: the 5-gram Witten-Bell n-gram (conf/model/ngram.yaml) of the default corpus
(motionlm.prepare.default_corpus). Prints, per task: best_first (Algorithm 1, pruned) and astar
iterations and times with their ratios, the exhaustive optimum's score beside astar's, astar plans
per second (heuristic cached: computed once per Problem, kept in its ``heuristics``; its loop in C,
motionlm.planning.csearch, with the Python loop's time beside it, interleaved) and the cold
time (heuristic included: a fresh Problem, median of ``--cold-repeats``), twice: truly cold (the
model's state enumeration and bound graph built too, as in a fresh process) and "shared" (a new
Problem of the same model, which reuses them: what a second task of one scene pays; the search
asserts the same plan and iterations); A* under the context-1, 2
and 4 bounds must give the same optimum. Then the long walks (:func:`motionlm.planning.long_walk_task`:
a right-hand window of 2 m every 4 m): A* within ``--long-s`` seconds and the beam (width 16) with
its certified gap (its cost minus the certified lower bound; 0 proves it optimal), both with the bound
of ``--long-context`` poses and ``--long-cell-m`` cells (any values give an admissible bound, so A*
stays exact; a finer cell and a longer context tighten it and cost more to build). Then beam with
the n-gram against beam with an LSTM scorer (same width, same heuristic).

``--json PATH`` writes ``{"paper_task1": {"astar_cold_ms_median", "astar_cold_shared_ms_median",
"astar_cached_ms_median", "astar_python_cached_ms_median", "best_first_ms_median"}, ..., "long": {"6": {"astar_ms", "beam_gap"}, ...}}`` (``astar_ms`` null
where A* ran out of its budget; it includes building the bound).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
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


def _time_c_and_python(fn, repeats: int) -> tuple[float, object, float, object]:
    """Median seconds and result of ``fn`` with A*'s loop in C and in Python
    (motionlm.planning.csearch.USE_C), interleaved: C, Python, C, Python, ..."""
    from motionlm.planning import csearch

    times: dict[bool, list[float]] = {True: [], False: []}
    out: dict[bool, object] = {}
    try:
        for _ in range(repeats):
            for use_c in (True, False):
                csearch.USE_C = use_c
                t0 = time.perf_counter()
                out[use_c] = fn()
                times[use_c].append(time.perf_counter() - t0)
    finally:
        csearch.USE_C = True
    return statistics.median(times[True]), out[True], statistics.median(times[False]), out[False]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--exhaustive-s", type=float, default=20.0,
                    help="time budget of the unpruned (merged) best-first reference per task; 0 skips it")
    ap.add_argument("--skip-neural", action="store_true")
    ap.add_argument("--cold-repeats", type=int, default=3, help="fresh Problems timed per task (A* cold)")
    ap.add_argument("--long", default="6,12,24,48", help="distances (m) of the long walks; '' skips them")
    ap.add_argument("--long-s", type=float, default=30.0, help="A* time budget per long walk (s)")
    ap.add_argument("--long-context", type=int, default=3, help="poses of context of the long walks' bound (1..4)")
    ap.add_argument("--long-cell-m", type=float, default=0.01, help="distance cell of the long walks' bound (m)")
    ap.add_argument("--json", default=None, metavar="PATH", help="write the medians as JSON to PATH")
    args = ap.parse_args(argv)

    from motionlm.errors import NoPlanFound
    from motionlm.planning import (Problem, TranslationModel, astar, beam, best_first, build_heuristic,
                                   long_walk_task, paper_task, validate)
    from motionlm.planning.search import clear_shared_bounds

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
           f"{'time x':>7} {'py A* ms':>8} {'py/C':>5} {'A* cold ms':>10} {'shared ms':>9} {'plans/s':>8} "
           f"{'A* score':>9} {'exhaust.':>9} {'bf score':>9}")
    print(hdr)
    print("-" * len(hdr))
    ok = True
    record: dict = {}
    for task in tasks:
        colds, shared = [], []
        for _ in range(max(1, args.cold_repeats)):
            clear_shared_bounds()  # truly cold: the model's state enumeration and bound graph too
            problem = Problem(task, lm, tm)  # a fresh problem: no heuristic built yet
            t0 = time.perf_counter()
            a_cold = astar(problem)
            colds.append(time.perf_counter() - t0)
            problem = Problem(task, lm, tm)  # a new task of the same model: its enumeration reused
            t0 = time.perf_counter()
            a_shared = astar(problem)
            shared.append(time.perf_counter() - t0)
            if a_shared.tokens != a_cold.tokens or a_shared.stats.iterations != a_cold.stats.iterations:
                ok = False
                print(f"A* with the shared enumeration differs on {task.name}")
        cold, cold_shared = statistics.median(colds), statistics.median(shared)
        t_bf, bf = _time(lambda: best_first(problem), max(3, args.repeats // 4))
        t_a, a, t_py, a_py = _time_c_and_python(lambda: astar(problem), args.repeats)
        if (a.tokens, a.steps, a.stats.iterations) != (a_py.tokens, a_py.steps, a_py.stats.iterations):
            ok = False
            print(f"A* in C and in Python disagree on {task.name}")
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
              f"{t_bf / t_a:7.1f} {t_py * 1e3:8.2f} {t_py / t_a:5.1f} {cold * 1e3:10.1f} {cold_shared * 1e3:9.1f} "
              f"{1.0 / t_a:8.1f} {a.score:9.4f} {ex:>9} {bf.score:9.4f}")
        record[task.name] = {"astar_cold_ms_median": cold * 1e3, "astar_cold_shared_ms_median": cold_shared * 1e3,
                             "astar_cached_ms_median": t_a * 1e3, "astar_python_cached_ms_median": t_py * 1e3,
                             "best_first_ms_median": t_bf * 1e3}
    print(f"A* plans/s, bound built fresh: "
          + " / ".join(f"{1e3 / r['astar_cold_ms_median']:.1f}" for r in record.values()) + " truly cold, "
          + " / ".join(f"{1e3 / r['astar_cold_shared_ms_median']:.1f}" for r in record.values())
          + " with the model's state enumeration shared (target >= 100); "
          + "bound cached: " + " / ".join(f"{1e3 / r['astar_cached_ms_median']:.0f}" for r in record.values())
          + " (target >= 500)")

    record["long"] = {}
    distances = [float(d) for d in args.long.split(",") if d.strip()]
    if distances:
        print(f"\nlong walks (right hand 2 m every 4 m, 5-gram WB): A* within {args.long_s:g} s, beam width 16 "
              f"with its certified gap; bound: context {args.long_context}, cell {args.long_cell_m:g} m")
        print(f"{'distance':>8} {'bound ms':>9} {'A* it':>8} {'A* ms':>9} {'A* cost':>9} {'beam ms':>8} "
              f"{'beam cost':>9} {'beam gap':>8} {'bound':>9}")
    for d in distances:
        task = long_walk_task(d).resolve_neutral(reps)
        problem = Problem(task, lm, tm)
        t0 = time.perf_counter()
        bound = build_heuristic(problem, context=args.long_context, cell_m=args.long_cell_m)
        t_h = time.perf_counter() - t0
        t0 = time.perf_counter()
        try:
            a = astar(problem, heuristic=bound, max_iterations=100_000_000, time_limit_s=args.long_s)
            t_a, a_it, a_cost = time.perf_counter() - t0, a.stats.iterations, f"{-a.score:9.4f}"
            if validate(a, task, translation=tm, scorer=lm):
                ok = False
                a_cost += "!"
        except NoPlanFound as exc:
            t_a, a_cost = None, f"({exc.reason})"
            a_it = exc.best_partial.stats.iterations if exc.best_partial is not None else 0
        t0 = time.perf_counter()
        b = beam(problem, width=16, heuristic=bound)
        t_b = time.perf_counter() - t0
        if validate(b, task, translation=tm, scorer=lm) or b.certified_gap < 0:
            ok = False
        a_ms = f"{(t_a + t_h) * 1e3:9.1f}" if t_a is not None else f"{'-':>9}"
        print(f"{d:8g} {t_h * 1e3:9.1f} {a_it:8d} {a_ms} {a_cost:>9} {t_b * 1e3:8.1f} {-b.score:9.4f} "
              f"{b.certified_gap:8.4f} {b.stats.cost_lower_bound:9.4f}")
        record["long"][f"{d:g}"] = {"astar_ms": (t_a + t_h) * 1e3 if t_a is not None else None,
                                    "beam_gap": b.certified_gap}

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
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(record, fh, indent=2)
        print(f"\nwrote {args.json}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
