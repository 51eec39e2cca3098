"""Re-planning from any state (issue 13 section 2): with the task unchanged a re-plan from every
prefix of an optimal A* plan is the rest of that plan; after a scene change the executed prefix
spliced with the re-plan validates (or NoPlanFound says why); holds carried over are respected.
Hand-made corpus and count-based Scorers (tests/test_planning_fixtures.py)."""

from __future__ import annotations

import dataclasses

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from motionlm.errors import ConfigError, NoPlanFound, TaskError
from motionlm.planning import (ContactWindow, Plan, PlanState, Problem, astar, build_heuristic, paper_task, replan,
                               replan_bound, splice, validate)
from test_planning_properties import MODELS, TM, feasible_tasks

SETTINGS = settings(max_examples=10, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])


def _rest_equal(rest: Plan, full: Plan, k: int) -> None:
    assert rest.tokens == full.tokens[k:]
    assert rest.start_m == pytest.approx(full.positions_m()[k], abs=1e-12)
    assert rest.positions_m() == pytest.approx(full.positions_m()[k:], abs=1e-9)
    assert [s.log10_prob for s in rest.steps] == pytest.approx([s.log10_prob for s in full.steps[k:]], abs=1e-12)


@pytest.mark.parametrize("n", [1, 3])
@pytest.mark.parametrize("model", ["bigram", "trigram"])
def test_replan_from_every_prefix_gives_the_rest_of_the_optimal_plan(n, model):
    lm = MODELS[model]
    problem = Problem(paper_task(n), lm, TM)
    full = astar(problem)
    fresh = Problem(paper_task(n), lm, TM)
    for k in range(len(full.tokens)):
        state = PlanState.from_plan_prefix(full, k)
        rest = replan(state, fresh, learn=False)  # the bound alone: A* breaks ties as it did from the start
        _rest_equal(rest, full, k)
        assert rest.certified_gap == 0.0 and splice(full, k, rest).tokens == full.tokens
        assert validate(splice(full, k, rest), paper_task(n), translation=TM, scorer=lm) == []
        # learned bounds (Adaptive A*): the same optimum; an exact tie (the bigram's mirror-image hand
        # poses have equal counts) may be broken the other way
        learned = replan(state, problem)
        assert -learned.score == pytest.approx(-full.score - _cost_before(full, k), abs=1e-9)
        assert validate(splice(full, k, learned), paper_task(n), translation=TM, scorer=lm) == []


@SETTINGS
@given(task=feasible_tasks(max_distance_m=3.0), frac=st.floats(0.0, 1.0))
def test_replan_of_random_tasks_continues_the_plan(task, frac):
    lm = MODELS["trigram"]
    problem = Problem(task, lm, TM)
    try:
        full = astar(problem)
    except NoPlanFound:
        return
    k = int(frac * (len(full.tokens) - 1))
    rest = replan(PlanState.from_plan_prefix(full, k), problem)
    assert -rest.score == pytest.approx(-full.score - _cost_before(full, k), abs=1e-9)  # the same optimum
    assert validate(splice(full, k, rest), task, translation=TM, scorer=lm) == []


def _cost_before(plan: Plan, k: int) -> float:
    """The cost of the poses before pose k (the re-plan pays pose k itself again)."""
    costs = [plan.start_penalty - plan.start_log10_prob] + [s.penalty - s.log10_prob for s in plan.steps]
    return sum(costs[:k])


class TestSceneChange:
    def _setup(self):
        lm = MODELS["trigram"]
        task = paper_task(1)  # right hand 1-3 m
        problem = Problem(task, lm, TM)
        return lm, task, problem, astar(problem)

    @pytest.mark.parametrize("change", ["window_ends_early", "new_window_ahead", "longer_walk"])
    def test_a_changed_scene_gives_a_valid_walk_or_says_why(self, change):
        lm, task, problem, full = self._setup()
        x = full.positions_m()
        k = max(i for i in range(len(x)) if x[i] < 0.8)  # before the hand window
        state = PlanState.from_plan_prefix(full, k)
        if change == "window_ends_early":
            new_task = dataclasses.replace(task, windows=(ContactWindow("RH", 1.0, 2.5),))
        elif change == "new_window_ahead":
            new_task = dataclasses.replace(task, windows=task.windows + (ContactWindow("LH", 3.5, 5.0),))
        else:
            new_task = dataclasses.replace(task, distance_m=8.0)
        new = Problem(new_task, lm, TM)
        try:
            rest = replan(state, new, previous=problem)
        except NoPlanFound as exc:
            assert exc.reason in NoPlanFound.REASONS
            return
        walk = splice(full, k, rest)
        assert validate(walk, new_task, translation=TM, scorer=lm) == []
        assert rest.tokens[0] == full.tokens[k] and rest.start_m == x[k]
        # exact: the same as a bound built from scratch for the new scene
        scratch = replan(state, Problem(new_task, lm, TM), learn=False)
        assert rest.score == pytest.approx(scratch.score, abs=1e-9)

    def test_the_incremental_bound_equals_the_one_built_from_scratch(self):
        lm, task, problem, full = self._setup()
        build_heuristic(problem)
        new_task = dataclasses.replace(task, windows=(ContactWindow("RH", 1.0, 2.5),))
        state = PlanState.from_plan_prefix(full, 3)
        new = Problem(new_task, lm, TM)
        inc = replan_bound(new, state, previous=problem)
        ref = build_heuristic(Problem(new_task, lm, TM), from_m=state.position_m)
        assert 0 < inc.rows_computed < ref.rows_computed  # the rows beyond the change were reused
        assert (inc.H == ref.H).all()

    def test_a_pose_the_changed_task_forbids_is_a_task_error(self):
        lm, task, problem, full = self._setup()
        x = full.positions_m()
        on_rail = [i for i, t in enumerate(full.tokens) if "RH" in t]
        if not on_rail:
            pytest.skip("the optimal plan never uses the right hand")
        k = on_rail[0]
        gone = dataclasses.replace(task, windows=(ContactWindow("RH", 1.0, max(1.0, x[k] - 0.2)),))
        with pytest.raises(TaskError, match="constraint 2"):
            replan(PlanState.from_plan_prefix(full, k), Problem(gone, lm, TM))


class TestHolds:
    def test_hold_used_before_the_replan_counts(self):
        lm = MODELS["trigram"]
        task = paper_task(1)
        full = astar(Problem(task, lm, TM))
        k = 0  # the start pose: both feet on the floor
        base = PlanState.from_plan_prefix(full, k)
        limit = task.max_hold_m["LF"]
        # a left foot that has already held its contact almost to the limit must let go soon
        tired = PlanState(history=base.history, position_m=base.position_m,
                          hold_m={**base.hold_m, "LF": limit - 0.05})
        rest = replan(tired, Problem(task, lm, TM))
        run = 0.0
        x = rest.positions_m()
        for i in range(1, len(rest.tokens)):
            if "LF" not in rest.tokens[i]:
                break
            run = x[i] - x[0]
        assert run + limit - 0.05 <= limit + 1e-9
        with pytest.raises(TaskError, match="constraint 3"):
            replan(PlanState(history=base.history, position_m=0.0, hold_m={**base.hold_m, "LF": limit + 0.1}),
                   Problem(task, lm, TM))

    def test_from_plan_prefix_measures_the_current_runs(self):
        full = astar(Problem(paper_task(1), MODELS["trigram"], TM))
        x = full.positions_m()
        for k, tok in enumerate(full.tokens):
            st_ = PlanState.from_plan_prefix(full, k)
            assert st_.token == tok and st_.position_m == x[k] and st_.history == full.tokens[:k + 1]
            for limb, used in st_.hold_m.items():
                j = k
                while j > 0 and limb in full.tokens[j - 1]:
                    j -= 1
                assert used == pytest.approx(x[k] - x[j])


class TestStateChecks:
    @pytest.mark.parametrize("kwargs, fragment", [
        ({"history": (), "position_m": 0.0}, "empty"),
        ({"history": ("LFRF_1",), "position_m": -1.0, "hold_m": {"LF": 0, "RF": 0}}, "position_m"),
        ({"history": ("LFRF_1",), "position_m": 0.0, "hold_m": {"LF": 0}}, "one hold"),
        ({"history": ("LFRF_1",), "position_m": 0.0, "hold_m": {"LF": 0, "RF": float("nan")}}, "hold_m"),
        ({"history": ("nonsense",), "position_m": 0.0}, "history"),
    ])
    def test_bad_states_are_refused(self, kwargs, fragment):
        with pytest.raises(TaskError, match=fragment):
            PlanState(**kwargs)

    def test_bad_calls_are_refused(self):
        problem = Problem(paper_task(1), MODELS["trigram"], TM)
        full = astar(problem)
        state = PlanState.from_plan_prefix(full, 2)
        with pytest.raises(ConfigError, match="strategy"):
            replan(state, problem, strategy="best_first")
        with pytest.raises(ConfigError, match="unknown options"):
            replan(state, problem, widht=3)
        with pytest.raises(ConfigError, match="k must be"):
            PlanState.from_plan_prefix(full, len(full.tokens))
        rest = replan(state, problem)
        with pytest.raises(ConfigError, match="splice"):
            PlanState.from_plan_prefix(rest, 1)

    def test_beam_replans_and_certifies(self):
        lm = MODELS["trigram"]
        problem = Problem(paper_task(3), lm, TM)
        full = astar(problem)
        state = PlanState.from_plan_prefix(full, len(full.tokens) // 2)
        rest = replan(state, problem, strategy="beam", width=8)
        assert rest.tokens[0] == state.token and rest.certified_gap >= 0
        assert -rest.score >= -replan(state, problem).score - 1e-9
        assert validate(splice(full, len(full.tokens) // 2, rest), paper_task(3), translation=TM, scorer=lm) == []

    def test_replan_json_roundtrip_keeps_the_start(self, tmp_path):
        problem = Problem(paper_task(1), MODELS["bigram"], TM)
        full = astar(problem)
        rest = replan(PlanState.from_plan_prefix(full, 4), problem)
        back = Plan.read_json(rest.save_json(tmp_path / "r.json"))
        assert back.start_m == rest.start_m > 0 and back.positions_m() == rest.positions_m()
        assert "start_m" not in full.to_dict()  # a plan from the start writes what it always wrote
