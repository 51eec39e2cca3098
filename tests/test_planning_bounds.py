"""The planner's bounds (issue 14): the heuristic never overestimates the cost still to pay, beam
certifies how far its plan can be from the optimum, and the long-walk tasks are laid out as the
benchmark describes. Hand-made corpus and count-based Scorers (tests/test_planning_fixtures.py)."""

from __future__ import annotations

import dataclasses

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from motionlm.errors import NoPlanFound, TaskError
from motionlm.planning import Plan, Problem, astar, beam, best_first, build_heuristic, long_walk_task, paper_task, validate
from motionlm.planning.search import MAX_CONTEXT
from test_planning_properties import CORPUS, MODELS, TM, feasible_tasks as small_tasks  # noqa: F401

SETTINGS = settings(max_examples=15, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])


def _cost_to_go_along(plan: Plan) -> list[tuple[tuple[int, ...], float, float]]:
    """(last MAX_CONTEXT pose ids, position, cost still to pay) after every pose of ``plan``."""
    costs = [plan.start_penalty - plan.start_log10_prob] + [s.penalty - s.log10_prob for s in plan.steps]
    total = sum(costs)
    out, paid, last = [], 0.0, (-1,) * MAX_CONTEXT
    vocab = MODELS["bigram"].vocab
    for tok, pos, c in zip(plan.tokens, plan.positions_m(), costs):
        paid += c
        last = last[1:] + (vocab.id(tok),)
        out.append((last, pos, total - paid))
    return out


@SETTINGS
@given(task=small_tasks(max_distance_m=2.0), model=st.sampled_from(sorted(MODELS)))
def test_bound_never_exceeds_the_exhaustive_cost_to_go(task, model):
    problem = Problem(task, MODELS[model], TM)
    exact = best_first(problem, prune_period=0, max_iterations=300_000, time_limit_s=30)
    a = astar(problem)
    assert a.tokens == exact.tokens or a.score == pytest.approx(exact.score, abs=1e-9)
    for ctx in (1, 3):
        h = build_heuristic(problem, context=ctx)
        for last, pos, to_go in _cost_to_go_along(exact):  # every prefix of the optimal plan
            assert h(last, pos) <= to_go + 1e-9


@pytest.mark.parametrize("n", [1, 2, 3])
def test_bound_along_the_optimal_paper_plan_never_overestimates(n):
    lm = MODELS["trigram"]
    problem = Problem(paper_task(n), lm, TM)
    a = astar(problem)
    assert validate(a, paper_task(n), translation=TM, scorer=lm) == []
    h = build_heuristic(problem)
    steps = _cost_to_go_along(a)
    assert all(h(last, pos) <= to_go + 1e-9 for last, pos, to_go in steps)
    assert steps[-1][2] == pytest.approx(0.0, abs=1e-9) and h(steps[-1][0], steps[-1][1]) == 0.0


class TestCertifiedGap:
    @SETTINGS
    @given(task=small_tasks(max_distance_m=4.0), model=st.sampled_from(sorted(MODELS)),
           width=st.sampled_from([1, 2, 4, 16]))
    def test_beam_gap_is_a_valid_certificate(self, task, model, width):
        problem = Problem(task, MODELS[model], TM)
        a = astar(problem, time_limit_s=20)
        assert a.certified_gap == 0.0
        try:
            b = beam(problem, width=width, time_limit_s=20)
        except NoPlanFound as exc:  # a narrow beam may drop every path that completes
            assert exc.reason == "budget"
            return
        assert b.certified_gap >= 0.0
        assert b.stats.cost_lower_bound <= -a.score + 1e-9  # never above the optimum
        if b.certified_gap == 0.0:  # a zero gap proves the beam's plan optimal
            assert b.score == pytest.approx(a.score, abs=1e-9)

    def test_beam_that_drops_nothing_certifies_its_optimum(self):
        problem = Problem(paper_task(1), MODELS["bigram"], TM)
        b = beam(problem, width=100_000)
        assert b.stats.pruned == 0 and b.certified_gap == 0.0
        assert b.score == pytest.approx(astar(problem).score, abs=1e-9)

    def test_a_narrow_beam_reports_a_positive_gap_when_it_misses(self):
        problem = Problem(paper_task(3), MODELS["trigram"], TM)
        a, b = astar(problem), beam(problem, width=4)
        assert b.certified_gap >= -b.score + a.score - 1e-9  # the gap covers the actual loss

    def test_best_first_certifies_nothing_and_the_bound_survives_json(self, tmp_path):
        problem = Problem(paper_task(1), MODELS["bigram"], TM)
        assert best_first(problem).certified_gap is None
        b = beam(problem, width=4)
        again = Plan.read_json(b.save_json(tmp_path / "plan.json"))
        assert again.stats.cost_lower_bound == b.stats.cost_lower_bound and again.certified_gap == b.certified_gap


class TestLongWalkTask:
    def test_six_metres_is_paper_task_one(self):
        t = long_walk_task(6.0)
        assert [(w.limb, w.start_m, w.end_m) for w in t.windows] == [("RH", 1.0, 3.0)]
        assert t.windows == paper_task(1).windows and t.distance_m == 6.0

    def test_a_window_every_period_within_the_walk(self):
        t = long_walk_task(12.0)
        assert [(w.start_m, w.end_m) for w in t.windows] == [(1.0, 3.0), (5.0, 7.0), (9.0, 11.0)]
        assert len(long_walk_task(48.0).windows) == 12
        assert [(w.start_m, w.end_m) for w in long_walk_task(10.0).windows] == [(1.0, 3.0), (5.0, 7.0)]

    @pytest.mark.parametrize("kwargs, fragment", [({"window_m": 4.0}, "shorter than period_m"),
                                                  ({"period_m": 0.0}, "period_m must be"),
                                                  ({"window_m": float("nan")}, "window_m must be")])
    def test_bad_layouts_are_refused(self, kwargs, fragment):
        with pytest.raises(TaskError, match=fragment):
            long_walk_task(12.0, **kwargs)

    def test_a_long_walk_plans_and_validates(self):
        lm = MODELS["bigram"]
        task = dataclasses.replace(long_walk_task(12.0), start_token="LFRF_1", end_token="LFRF_1")
        problem = Problem(task, lm, TM)
        a, b = astar(problem), beam(problem)
        for p in (a, b):
            assert validate(p, task, translation=TM, scorer=lm) == []
        assert b.score <= a.score + 1e-9 and b.certified_gap >= -b.score + a.score - 1e-9
