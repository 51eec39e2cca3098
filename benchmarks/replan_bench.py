"""Re-planning benchmark: re-plans per second along each paper task, the cost of a scene change.

    python benchmarks/replan_bench.py [--points 10] [--repeats 3] [--seed 0] [--skip-neural] [--json PATH]

Model: the 5-gram Witten-Bell n-gram (conf/model/ngram.yaml) of the default corpus. Per paper task
the A* plan from the start is computed once (`first ms`: its bound built once, the scene's); then at
``--points`` poses evenly spread along it the walk is re-planned from the state there
(:meth:`motionlm.planning.PlanState.from_plan_prefix`, :func:`motionlm.planning.replan`):

- ``replan ms``: A* re-plan, the bound reused, learned bounds on (the default: the states the
  first plan's search expanded and every earlier re-plan's), median over the points;
  ``replans/s`` = 1 / that median. ``no-learn ms``: the same with ``learn=False`` (the DP bound
  only). Every re-plan must give the rest of the plan (the task is unchanged).
- ``scene ms``: a scene change at each point: the first hand window still ahead ends 0.5 m
  early (or, without one, the walk is 1 m longer); a new Problem, its bound built incrementally
  from the old scene's (``previous``) and the re-plan, median; every spliced walk must validate.
- ``beam ms``: beam (width 16, penalty bound) re-plans with the n-gram and with an LSTM scorer
  (trained here for 8 epochs, seconds), median, and the ratio lstm / n-gram (target <= 5); a beam
  of the briefly trained LSTM that finds no plan is timed all the same and counted.

``--json PATH`` writes ``{"paper_task1": {"replans_per_s_median", "scene_change_ms_median"}, ...}``.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import sys
import time


def _ms(fn, repeats: int) -> tuple[float, object]:
    """(median ms of ``repeats`` calls, the last result): plan_bench's timer in milliseconds."""
    from plan_bench import _time  # benchmarks/ is on the path when this file runs as a script

    t, out = _time(fn, repeats)
    return t * 1e3, out


def changed_scene(task, position_m: float):
    """The task with the first hand window still ahead of ``position_m`` ending 0.5 m early (a
    handrail that ends sooner); without one, the walk 1 m longer."""
    from motionlm.planning import ContactWindow

    for i, w in enumerate(task.windows):
        if w.limb in ("LH", "RH") and w.end_m - 0.5 > max(position_m, w.start_m) + 0.05:
            wins = task.windows[:i] + (ContactWindow(w.limb, w.start_m, w.end_m - 0.5),) + task.windows[i + 1:]
            return dataclasses.replace(task, windows=wins), f"{w.limb} window ends at {w.end_m - 0.5:g} m"
    return dataclasses.replace(task, distance_m=task.distance_m + 1.0), f"walk {task.distance_m + 1:g} m"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--points", type=int, default=10, help="re-plan points along each walk")
    ap.add_argument("--repeats", type=int, default=3, help="timed repeats per point (median)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--skip-neural", action="store_true")
    ap.add_argument("--json", default=None, metavar="PATH", help="write the medians as JSON to PATH")
    args = ap.parse_args(argv)

    from motionlm._io import atomic_write_json
    from motionlm.errors import NoPlanFound, TaskError
    from motionlm.lm.factory import fit_scorer
    from motionlm.planning import (PlanState, Problem, TranslationModel, astar, paper_task, replan, replan_bound,
                                   splice, validate)
    from motionlm.prepare import default_corpus

    corpus, catalogue = default_corpus(args.seed)
    lm = fit_scorer({"kind": "ngram", "order": 5, "smoothing": "wb", "interpolate": False, "cutoffs": "default"},
                    corpus.token_lists())
    tm = TranslationModel().fit(corpus)
    tasks = [dataclasses.replace(paper_task(n), start_token="neutral", end_token="neutral")
             .resolve_neutral(catalogue.representatives_) for n in (1, 2, 3)]
    neural = None
    if not args.skip_neural:
        try:
            t0 = time.perf_counter()
            neural = fit_scorer({"kind": "lstm", "d_model": 64, "epochs": 8, "progress": False, "num_threads": 1},
                                corpus.token_lists(), seed=args.seed)
            print(f"LSTM fitted in {time.perf_counter() - t0:.1f} s")
        except Exception as exc:  # noqa: BLE001 - reported
            print(f"neural scorer: not available ({type(exc).__name__}: {exc})")

    hdr = (f"{'task':12} {'poses':>5} {'first ms':>8} {'replan ms':>9} {'replans/s':>9} {'no-learn ms':>11} "
           f"{'scene ms':>8} {'beam ngram':>10} {'beam lstm':>9} {'lstm/ngram':>10}")
    print(hdr + "\n" + "-" * len(hdr))
    ok, record = True, {}
    for task in tasks:
        problem = Problem(task, lm, tm)
        t0 = time.perf_counter()
        full = astar(problem)
        t_first = (time.perf_counter() - t0) * 1e3
        n = len(full.tokens)
        points = sorted({round(i * (n - 2) / max(1, args.points - 1)) for i in range(args.points)})
        # the first plan's search taught the problem nothing (plain astar): one re-plan from the start does
        replan(PlanState.from_plan_prefix(full, 0), problem)
        t_re, t_nolearn, t_scene, t_bn, t_bl = [], [], [], [], []
        beam_fails = 0
        for k in points:
            state = PlanState.from_plan_prefix(full, k)
            ms, r = _ms(lambda: replan(state, problem), args.repeats)
            t_re.append(ms)
            if r.tokens != full.tokens[k:]:
                ok = False
                print(f"  {task.name} k={k}: the re-plan is not the rest of the plan")
            t_nolearn.append(_ms(lambda: replan(state, problem, learn=False), 1)[0])
            new_task, _ = changed_scene(task, state.position_m)

            def scene():
                new = Problem(new_task, lm, tm)
                replan_bound(new, state, previous=problem)
                return new, replan(state, new)

            try:
                ms, (new, r2) = _ms(scene, 1)
                t_scene.append(ms)
                errs = validate(splice(full, k, r2), new_task, translation=tm, scorer=lm)
                if errs:
                    ok = False
                    print(f"  {task.name} k={k}: INVALID after the scene change: {errs[:2]}")
            except (NoPlanFound, TaskError) as exc:
                print(f"  {task.name} k={k}: scene change: {type(exc).__name__}: {exc}")
            t_bn.append(_ms(lambda: replan(state, problem, strategy="beam", width=16, heuristic="penalty"), 1)[0])
            if neural is not None:
                pl = Problem(task, neural, tm)
                t0 = time.perf_counter()
                try:
                    replan(state, pl, strategy="beam", width=16, heuristic="penalty")
                except NoPlanFound:  # the briefly trained LSTM's beam may find no plan: timed all the same
                    beam_fails += 1
                t_bl.append((time.perf_counter() - t0) * 1e3)
        med = statistics.median
        rate = 1e3 / med(t_re)
        record[task.name] = {"replans_per_s_median": rate, "scene_change_ms_median": med(t_scene) if t_scene else None}
        bl = f"{med(t_bl):9.1f} {med(t_bl) / med(t_bn):10.1f}" if t_bl else f"{'-':>9} {'-':>10}"
        if beam_fails:
            bl += f" (lstm beam found no plan at {beam_fails} of {len(points)} points)"
        print(f"{task.name:12} {n:5d} {t_first:8.1f} {med(t_re):9.2f} {rate:9.1f} {med(t_nolearn):11.2f} "
              f"{med(t_scene) if t_scene else float('nan'):8.1f} {med(t_bn):10.1f} {bl}")
    print("re-plans/s (median over the points): " + " / ".join(f"{r['replans_per_s_median']:.0f}" for r in record.values())
          + " (target >= 100)")
    if args.json:
        print(f"wrote {atomic_write_json(args.json, record)}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
