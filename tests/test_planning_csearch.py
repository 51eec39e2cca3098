"""The compiled A* loop (motionlm.planning.csearch) against the Python one (search._astar_run).

Same plans (tokens, positions, per-step log10 P and penalties to the last bit), the same
iteration, expansion and model-call counts and the same NoPlanFound (reason, message, best partial
plan) on random tasks with count-based scorers, tasks with a slip limit, budgets and infeasible
holds; on the default corpus's 5-gram: the paper's three tasks and the 6 m and 12 m long walks.
Also: which searches fall back to Python, and the model graph shared between Problems."""

from __future__ import annotations

import dataclasses

import pytest
from hypothesis import given
from hypothesis import strategies as st

from motionlm.errors import NoPlanFound
from motionlm.planning import ContactWindow, Problem, Task, astar, csearch, long_walk_task, paper_task
from motionlm.planning.csearch import model_graph
from test_planning_properties import MODELS, SETTINGS, TM, feasible_tasks
from test_planning_slip import REPS, SLIP_M


def _run(problem: Problem, *, use_c: bool, **options):
    """(plan or None, NoPlanFound or None) with the C loop on or off."""
    old = csearch.USE_C
    csearch.USE_C = use_c
    try:
        return astar(problem, **options), None
    except NoPlanFound as exc:
        return None, exc
    finally:
        csearch.USE_C = old


def _same(plan_a, plan_b) -> None:
    """Equal plans to the last bit and equal search counts (times aside)."""
    assert plan_a.tokens == plan_b.tokens
    assert plan_a.steps == plan_b.steps  # positions, translations, log10 P, penalties, estimated: exact
    assert (plan_a.start_log10_prob, plan_a.start_penalty, plan_a.complete) == \
        (plan_b.start_log10_prob, plan_b.start_penalty, plan_b.complete)
    drop = {"time_s": 0.0, "heuristic_time_s": 0.0}
    assert dataclasses.replace(plan_a.stats, **drop) == dataclasses.replace(plan_b.stats, **drop)


def _compare(task: Task, scorer, translation=TM, *, representatives=None, **options):
    """The C and the Python loop on fresh Problems; returns the C plan (None after NoPlanFound)."""
    py_plan, py_exc = _run(Problem(task, scorer, translation, representatives=representatives), use_c=False,
                           **options)
    problem = Problem(task, scorer, translation, representatives=representatives)
    c_plan, c_exc = _run(problem, use_c=True, **options)
    if any(h is not None and h.lm_costs is not None for h in problem.heuristics.values()):
        assert any(isinstance(k, tuple) and k[0] == "graph" for k in problem.model_graphs)  # C ran
    assert (py_exc is None) == (c_exc is None), (py_exc, c_exc)
    if py_exc is not None:
        assert (c_exc.reason, str(c_exc)) == (py_exc.reason, str(py_exc))
        assert (c_exc.best_partial is None) == (py_exc.best_partial is None)
        if py_exc.best_partial is not None:
            _same(c_exc.best_partial, py_exc.best_partial)
        return None
    _same(c_plan, py_plan)
    return c_plan


@SETTINGS
@given(task=feasible_tasks(), model=st.sampled_from(sorted(MODELS)), context=st.sampled_from([1, 2, 3]))
def test_random_tasks_give_the_same_plans(task, model, context):
    _compare(task, MODELS[model], context=context, time_limit_s=30)


@SETTINGS
@given(task=feasible_tasks(max_distance_m=4.0), model=st.sampled_from(sorted(MODELS)),
       slip=st.sampled_from([SLIP_M, 0.5, 0.2]))
def test_random_tasks_with_a_slip_limit_give_the_same_plans_or_failures(task, model, slip):
    _compare(dataclasses.replace(task, max_slip_m=slip), MODELS[model], representatives=REPS, time_limit_s=30)


@pytest.mark.parametrize("budget", [1, 2, 5, 30])
def test_the_iteration_budget_stops_both_alike(budget):
    task = Task(name="budget", distance_m=4.0, windows=(ContactWindow("RH", 1.0, 3.0),))
    plan = _compare(task, MODELS["trigram"], max_iterations=budget)
    assert (plan is None) == (budget < 30)  # 30 iterations reach the goal


def test_impossible_holds_fail_alike():
    task = Task(name="holds", distance_m=3.0, max_hold_m={"LF": 0.05, "RF": 0.05})
    for model in MODELS.values():
        assert _compare(task, model) is None


def test_the_time_budget_stops_the_c_loop():
    task = Task(name="time", distance_m=5.0, windows=(ContactWindow("RH", 1.0, 3.0),))
    with pytest.raises(NoPlanFound, match="time budget") as exc:
        astar(Problem(task, MODELS["trigram"], TM), time_limit_s=1e-9)
    assert exc.value.reason == "budget"


def test_the_node_budget_stops_the_c_loop(monkeypatch):
    monkeypatch.setattr(csearch, "MAX_SEARCH_NODES", 50)
    task = Task(name="nodes", distance_m=5.0, windows=(ContactWindow("RH", 1.0, 3.0),))
    with pytest.raises(NoPlanFound, match="memory budget of 50 stored paths") as exc:
        astar(Problem(task, MODELS["trigram"], TM))
    assert exc.value.reason == "budget" and exc.value.best_partial is not None


def test_the_python_loop_runs_where_c_does_not_apply():
    task = Task(name="fallback", distance_m=3.0)
    for kind in ("penalty", "none"):
        problem = Problem(task, MODELS["bigram"], TM)
        astar(problem, heuristic=kind)
        assert not any(k[0] == "graph" for k in problem.model_graphs if isinstance(k, tuple))
    problem = Problem(task, MODELS["bigram"], TM)
    astar(problem)
    assert ("graph", 3) in problem.model_graphs


def test_the_model_graph_is_shared_between_problems_of_one_model():
    lm = MODELS["trigram"]
    a = Problem(Task(name="a", distance_m=2.0), lm, TM)
    b = Problem(Task(name="b", distance_m=5.0, penalty_per_unused_contact=0.5), lm, TM)
    ga, gb = model_graph(a), model_graph(b)
    assert ga is gb and ga is not None
    # node 0 is <s> start; every edge lands on a node whose last pose is the edge's successor
    assert ga.keys[0][1][-1] == a.start_id
    for n in range(len(ga.keys)):
        succ = [b_ for b_, _, _ in a.succ[int(ga.node_token[n])]]
        nxt = ga.edge_next[ga.node_off[n]:ga.node_off[n + 1]]
        assert len(succ) == len(nxt)
        for b_, j in zip(succ, nxt):
            assert j == -1 or ga.node_token[j] == b_
    hands = Problem(Task(name="c", distance_m=5.0, windows=(ContactWindow("LH", 1.0, 2.0),)), lm, TM)
    assert model_graph(hands) is not ga  # other usable limbs: another graph


@pytest.mark.parametrize("order", [3, 5])
def test_an_ngram_model_gives_the_same_plans(order):
    """The real n-gram scorer (tuple states, float32 rows) on the hand-made corpus: quick."""
    from motionlm.lm.factory import fit_scorer
    from test_planning_properties import CORPUS

    lm = fit_scorer({"kind": "ngram", "order": order, "smoothing": "wb"}, CORPUS.token_lists())
    tasks = [Task(name="hands", distance_m=4.0, windows=(ContactWindow("RH", 1.0, 3.0), ContactWindow("LH", 2.0, 3.5))),
             Task(name="plain", distance_m=3.0, penalty_per_unused_contact=0.5),
             Task(name="slip", distance_m=3.0, windows=(ContactWindow("RH", 0.5, 2.5),), max_slip_m=SLIP_M)]
    for task in tasks:
        _compare(task, lm, representatives=REPS)


# ---- the default corpus's 5-gram (the benchmark's model) ------------------------------------------


@pytest.fixture(scope="module")
def default_model():
    from motionlm.lm.factory import fit_scorer
    from motionlm.planning import TranslationModel
    from motionlm.prepare import default_corpus

    corpus, catalogue = default_corpus(0)
    lm = fit_scorer({"kind": "ngram", "order": 5, "smoothing": "wb", "interpolate": False, "cutoffs": "default"},
                    corpus.token_lists())
    return lm, TranslationModel().fit(corpus), catalogue.representatives_


@pytest.mark.slow  # the default corpus and its 5-gram: ~20 s on 2 cores
@pytest.mark.parametrize("number", [1, 2, 3])
def test_paper_tasks_give_the_same_plans(default_model, number):
    lm, tm, reps = default_model
    plan = _compare(paper_task(number, representatives=reps), lm, tm)
    assert plan is not None and plan.stats.iterations > 1


@pytest.mark.slow
@pytest.mark.parametrize("distance_m", [6.0, 12.0])
def test_long_walks_give_the_same_plans(default_model, distance_m):
    lm, tm, reps = default_model
    assert _compare(long_walk_task(distance_m).resolve_neutral(reps), lm, tm, max_iterations=200_000,
                    time_limit_s=60) is not None


@pytest.mark.slow
def test_a_paper_task_with_a_slip_limit_gives_the_same_plan(default_model):
    lm, tm, reps = default_model
    task = dataclasses.replace(paper_task(1, representatives=reps), max_slip_m=0.25)
    _compare(task, lm, tm, representatives=reps)
