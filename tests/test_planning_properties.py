"""Property tests of the planner: random feasible tasks give valid plans (astar exact, beam never
better than astar), random infeasible tasks raise NoPlanFound with the right reason, within budget."""

from __future__ import annotations

import time

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from motionlm.errors import NoPlanFound
from motionlm.planning import ContactWindow, Problem, Task, TranslationModel, astar, beam, best_first, validate
from test_planning_fixtures import BigramScorer, TrigramScorer, walk_corpus

CORPUS = walk_corpus(n_motions=60, seed=1)
TM = TranslationModel().fit(CORPUS)
MODELS = {"bigram": BigramScorer(CORPUS.token_lists()), "trigram": TrigramScorer(CORPUS.token_lists())}
SETTINGS = settings(max_examples=25, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])


@st.composite
def feasible_tasks(draw, max_distance_m: float = 5.0):
    d = draw(st.floats(1.0, max_distance_m))
    windows = []
    for limb in ("LH", "RH"):
        if draw(st.booleans()):
            a = draw(st.floats(0.0, d))
            b = draw(st.floats(a, d))
            windows.append(ContactWindow(limb, a, b))
    pen = draw(st.sampled_from([0.0, 0.5, 2.0, 3.0]))
    hand_hold = draw(st.floats(0.0, 2.0))
    return Task(name="random", distance_m=d, windows=tuple(windows), penalty_per_unused_contact=pen,
                max_hold_m={"LH": hand_hold, "RH": hand_hold})


@SETTINGS
@given(task=feasible_tasks(), model=st.sampled_from(sorted(MODELS)))
def test_feasible_tasks_give_valid_plans(task, model):
    lm = MODELS[model]
    problem = Problem(task, lm, TM)
    a = astar(problem, time_limit_s=20)
    b = beam(problem, width=16, time_limit_s=20)
    for p in (a, b):
        assert validate(p, task, translation=TM, scorer=lm) == []
    assert b.score <= a.score + 1e-9


@SETTINGS
@given(task=feasible_tasks(max_distance_m=2.0), model=st.sampled_from(sorted(MODELS)))
def test_astar_matches_exhaustive_search(task, model):
    problem = Problem(task, MODELS[model], TM)
    exact = best_first(problem, prune_period=0, max_iterations=300_000, time_limit_s=30)
    assert astar(problem).score == pytest.approx(exact.score, abs=1e-9)


@SETTINGS
@given(d=st.floats(3.0, 6.0), gap_start=st.floats(0.5, 1.5), gap_m=st.floats(0.6, 1.5),
       strategy=st.sampled_from(["best_first", "astar", "beam"]))
def test_a_gap_in_the_floor_makes_the_distance_unreachable(d, gap_start, gap_m, strategy):
    end = min(gap_start + gap_m, d - 0.1)
    wins = tuple(ContactWindow(f, a, b) for f in ("LF", "RF") for a, b in ((0.0, gap_start), (end, d)))
    task = Task(name="gap", distance_m=d, windows=wins)
    fn = {"best_first": best_first, "astar": astar, "beam": beam}[strategy]
    t0 = time.perf_counter()
    with pytest.raises(NoPlanFound) as exc:
        fn(Problem(task, MODELS["bigram"], TM), max_iterations=2000, time_limit_s=5)
    assert exc.value.reason == "distance_unreachable"
    assert time.perf_counter() - t0 < 5


@SETTINGS
@given(hold=st.floats(0.0, 0.04), d=st.floats(1.0, 6.0), strategy=st.sampled_from(["best_first", "astar"]))
def test_impossible_foot_holds_raise_hold_limit(hold, d, strategy):
    task = Task(name="hold", distance_m=d, max_hold_m={"LF": hold, "RF": hold})
    fn = {"best_first": best_first, "astar": astar}[strategy]
    with pytest.raises(NoPlanFound) as exc:
        fn(Problem(task, MODELS["trigram"], TM), max_iterations=2000, time_limit_s=5)
    assert exc.value.reason == "hold_limit"


@SETTINGS
@given(budget=st.integers(1, 20), strategy=st.sampled_from(["best_first", "astar", "beam"]))
def test_small_budgets_stop_with_budget_reason(budget, strategy):
    task = Task(name="long", distance_m=6.0, windows=(ContactWindow("RH", 1.0, 3.0),))
    fn = {"best_first": best_first, "astar": lambda p, **k: astar(p, heuristic="none", **k), "beam": beam}[strategy]
    with pytest.raises(NoPlanFound) as exc:
        fn(Problem(task, MODELS["bigram"], TM), max_iterations=budget)
    assert exc.value.reason == "budget" and exc.value.best_partial is not None
    assert exc.value.best_partial.stats.iterations <= budget
