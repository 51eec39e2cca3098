"""The slip constraint (``Task.max_slip_m``): a held limb's poses must agree on where its contact is.

Off (None) it changes nothing; on, A* equals the exhaustive search (no state merging), every
strategy's plan satisfies validate(), which names the limb, the poses and the slip of a violation;
re-planning carries each held limb's slip interval. Hand-made corpus, count-based Scorers and
seeded random representatives (tests/test_planning_fixtures.py)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from motionlm.errors import ConfigError, NoPlanFound, TaskError
from motionlm.planning import (ContactWindow, PlanState, Problem, Task, astar, beam, best_first, paper_task, plan,
                               replan, splice, validate)
from motionlm.planning.slip import contact_offsets_x_m
from motionlm.planning.task import LIMB_ORDER
from motionlm.segmentation.taxonomy import support_limbs, token_support
from test_planning_properties import MODELS, SETTINGS, TM, feasible_tasks


def _representatives(seed: int = 0) -> dict[str, np.ndarray]:
    """token -> (12,): feet about under the pelvis, hands ahead of it, seeded (the poses disagree
    by up to ~0.3 m about where a held limb is)."""
    rng = np.random.default_rng(seed)
    out = {}
    for tok in sorted(TM.tokens_):
        v = np.zeros((4, 3))
        v[:2, 0] = rng.uniform(-0.3, 0.3, 2)
        v[2:, 0] = rng.uniform(0.0, 0.5, 2)
        v[:, 1] = (0.1, -0.1, 0.3, -0.3)
        v[:, 2] = (-0.9, -0.9, 0.1, 0.1)
        out[tok] = v.reshape(12)
    return out


REPS = _representatives()
#: a limit that binds on the hand-made corpus's plans (they hold a foot or a hand for 1-2 m of walk)
SLIP_M = 1.0


def _slips(p, reps=REPS) -> dict[str, float]:
    """Per limb, the largest spread of the contact's world x over one hold (independent recount)."""
    off = contact_offsets_x_m(reps)
    x = p.positions_m()
    out = {}
    for i, limb in enumerate(LIMB_ORDER):
        run, worst = [], 0.0
        for j, tok in enumerate(list(p.tokens) + [None]):
            if tok is not None and limb in support_limbs(token_support(tok)):
                run.append(x[j] + off[tok][i])
            elif run:
                worst, run = max(worst, max(run) - min(run)), []
        out[limb] = worst
    return out


def _with_slip(task: Task, slip: float | None) -> Task:
    return dataclasses.replace(task, max_slip_m=slip)


# ---- the option ----------------------------------------------------------------------------------


def test_max_slip_is_checked_and_written_only_when_set():
    assert Task(distance_m=2.0).max_slip_m is None
    assert "max_slip_m" not in Task(distance_m=2.0).to_dict()  # existing run records unchanged
    assert Task(distance_m=2.0, max_slip_m=0.2).to_dict()["max_slip_m"] == 0.2
    assert Task.from_config({"distance_m": 2.0, "max_slip_m": 0.1}).max_slip_m == 0.1
    for bad in (-0.1, float("nan"), float("inf"), "0.1", True):
        with pytest.raises(TaskError, match="max_slip_m"):
            Task(distance_m=2.0, max_slip_m=bad)
    assert Task(distance_m=2.0, max_slip_m=0.1) != Task(distance_m=2.0)


def test_slip_needs_the_representatives():
    task = _with_slip(paper_task(1), 1.5)
    with pytest.raises(ConfigError, match="representatives"):
        Problem(task, MODELS["bigram"], TM)
    with pytest.raises(ConfigError, match="representatives"):
        plan(task, MODELS["bigram"], TM)
    reps = {t: v for t, v in REPS.items() if t != "LF_1"}
    with pytest.raises(ConfigError, match="LF_1"):
        Problem(task, MODELS["bigram"], TM, representatives=reps)
    p = plan(task, MODELS["bigram"], TM, representatives=REPS)
    with pytest.raises(ConfigError, match="representatives"):
        validate(p, task, translation=TM)


@pytest.mark.parametrize("n", [1, 2, 3])
def test_off_the_plans_are_unchanged(n):
    """max_slip_m=None: representatives given or not, every strategy plans exactly as before."""
    lm = MODELS["trigram"]
    task = paper_task(n)
    for fn in (astar, beam):
        a, b = fn(Problem(task, lm, TM)), fn(Problem(task, lm, TM, representatives=REPS))
        assert a.tokens == b.tokens and a.steps == b.steps and a.stats.iterations == b.stats.iterations


# ---- exactness and validity -------------------------------------------------------------------


@SETTINGS
@given(task=feasible_tasks(max_distance_m=2.0), model=st.sampled_from(sorted(MODELS)),
       slip=st.sampled_from([0.2, 0.5, 1.0]))
def test_astar_with_slip_equals_the_exhaustive_search(task, model, slip):
    """Exhaustive: uniform-cost search over every path (no state merged), so equal scores show that
    A*'s merging of states (the slip intervals in the key) loses nothing."""
    task = _with_slip(task, slip)
    problem = Problem(task, MODELS[model], TM, representatives=REPS)
    try:
        exact = best_first(problem, prune_period=0, max_iterations=300_000, time_limit_s=30)
    except NoPlanFound as exc:
        assert exc.reason in ("slip_limit", "hold_limit")
        with pytest.raises(NoPlanFound):
            astar(problem)
        return
    a = astar(problem)
    assert a.score == pytest.approx(exact.score, abs=1e-9)
    for p in (a, exact, beam(problem, width=16, time_limit_s=20)):
        assert validate(p, task, translation=TM, scorer=MODELS[model], representatives=REPS) == []
        assert max(_slips(p).values()) <= slip + 1e-9


@pytest.mark.parametrize("n", [1, 3])
def test_a_binding_limit_changes_the_plan_and_validate_names_the_slip(n):
    lm = MODELS["trigram"]
    free = astar(Problem(paper_task(n), lm, TM))
    worst_limb, worst = max(_slips(free).items(), key=lambda kv: kv[1])
    limit = round(worst * 0.6, 3)
    task = _with_slip(paper_task(n), limit)
    errs = validate(free, task, translation=TM, scorer=lm, representatives=REPS)
    assert any(e.startswith(f"{worst_limb} holds one contact from pose") and "slip" in e and f"{limit}" in e
               for e in errs), errs
    try:
        held = astar(Problem(task, lm, TM, representatives=REPS))
    except NoPlanFound as exc:
        assert exc.reason == "slip_limit" and "max_slip_m" in str(exc)
        return
    assert validate(held, task, translation=TM, scorer=lm, representatives=REPS) == []
    assert held.score <= free.score + 1e-9 and max(_slips(held).values()) <= limit + 1e-9
    # a limit that never binds gives the free optimum back
    loose = astar(Problem(_with_slip(paper_task(n), 100.0), lm, TM, representatives=REPS))
    assert loose.tokens == free.tokens


def test_no_room_to_slip_is_reported_as_the_slip_limit():
    task = _with_slip(Task(name="tight", distance_m=1.5), 0.0)
    with pytest.raises(NoPlanFound) as exc:
        astar(Problem(task, MODELS["bigram"], TM, representatives=REPS))
    assert exc.value.reason == "slip_limit" and "max_slip_m=0.0" in str(exc.value)


# ---- re-planning -------------------------------------------------------------------------------


@pytest.mark.parametrize("n", [1, 3])
def test_replan_from_every_prefix_of_a_slip_plan_gives_its_rest(n):
    lm = MODELS["trigram"]
    task = _with_slip(paper_task(n), SLIP_M)
    full = astar(Problem(task, lm, TM, representatives=REPS))
    fresh = Problem(task, lm, TM, representatives=REPS)
    for k in range(len(full.tokens)):
        state = PlanState.from_plan_prefix(full, k, problem=fresh)
        assert set(state.slip_m) == set(state.hold_m)
        rest = replan(state, fresh, learn=False)
        assert rest.tokens == full.tokens[k:]
        assert validate(splice(full, k, rest), task, translation=TM, scorer=lm, representatives=REPS) == []
        learned = splice(full, k, replan(state, fresh))  # Adaptive A*: the learned keys carry the slip too
        assert learned.score == pytest.approx(full.score, abs=1e-9)
        assert validate(learned, task, translation=TM, scorer=lm, representatives=REPS) == []


def test_plan_state_slip_intervals():
    assert PlanState.from_plan_prefix(astar(Problem(paper_task(1), MODELS["bigram"], TM)), 3).slip_m == {}
    with pytest.raises(TaskError, match="does not hold"):
        PlanState(history=("LFRF_1", "LF_1"), position_m=0.1, hold_m={"LF": 0.1}, slip_m={"RF": (0.0, 0.1)})
    with pytest.raises(TaskError, match="min <= max"):
        PlanState(history=("LFRF_1", "LF_1"), position_m=0.1, hold_m={"LF": 0.1}, slip_m={"LF": (0.2, 0.1)})
    # a hold whose executed poses already slip more than the task allows: leave the contact first
    task = _with_slip(Task(name="t", distance_m=2.0), 0.1)
    problem = Problem(task, MODELS["bigram"], TM, representatives=REPS)
    x = 0.1 + contact_offsets_x_m(REPS)["LF_1"][0]
    state = PlanState(history=("LFRF_1", "LF_1"), position_m=0.1, hold_m={"LF": 0.1}, slip_m={"LF": (x - 0.5, x)})
    with pytest.raises(TaskError, match="slips more than"):
        replan(state, problem)


def test_a_window_that_ends_early_replans_within_the_slip():
    lm = MODELS["trigram"]
    task = _with_slip(paper_task(1), SLIP_M)
    full = astar(Problem(task, lm, TM, representatives=REPS))
    k = len(full.tokens) // 3
    wins = tuple(ContactWindow(w.limb, w.start_m, max(w.start_m, w.end_m - 0.5)) for w in task.windows)
    changed = dataclasses.replace(task, windows=wins)
    problem = Problem(changed, lm, TM, representatives=REPS)
    state = PlanState.from_plan_prefix(full, k, problem=problem)
    try:
        rest = replan(state, problem)
    except (NoPlanFound, TaskError) as exc:  # the change may leave no continuation: said so
        assert str(exc)
        return
    assert validate(splice(full, k, rest), changed, translation=TM, scorer=lm, representatives=REPS) == []


def test_contact_offsets_take_each_skeletons_com_and_refuse_a_bad_representative():
    # the offsets are rep.x - com.x per limb, scaled; every skeleton's CoM comes from one
    # vectorised call, the same as skeleton_com_x_m's pose by pose
    from motionlm.motion.synthetic.body import SKELETON_NAMES
    from motionlm.planning.slip import skeleton_com_x_m

    rng = np.random.default_rng(3)
    toks = sorted(REPS)[:6]
    skels = {tok: (SKELETON_NAMES, None, rng.normal(0.0, 0.3, (len(SKELETON_NAMES), 3))) for tok in toks[:4]}
    skels[toks[4]] = (("pelvis",), (-1,), np.zeros((1, 3)))  # not the generator's joints: CoM at the pelvis
    off = contact_offsets_x_m({t: REPS[t] for t in toks}, skels, scale=0.9)
    assert list(off) == toks
    for tok in toks:
        expect = 0.9 * (REPS[tok].reshape(4, 3)[:, 0] - skeleton_com_x_m(skels.get(tok)))
        assert off[tok].tobytes() == expect.tobytes()
    assert skeleton_com_x_m(skels[toks[0]]) != 0.0 and skeleton_com_x_m(skels[toks[4]]) == 0.0
    for bad in (np.zeros(11), np.r_[np.zeros(11), np.nan]):
        with pytest.raises(ConfigError, match=f"the representative of {toks[1]} must be 12 finite numbers"):
            contact_offsets_x_m({toks[0]: REPS[toks[0]], toks[1]: bad})
