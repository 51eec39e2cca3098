"""Re-planning while walking: plan the rest of a walk from any state, not only from the start pose.

A :class:`PlanState` is where the robot is: the poses executed so far (the model conditions on
them), the CoM position along the walk, and how long each limb in contact has held its current
contact. :func:`replan` plans from it for a :class:`~motionlm.planning.search.Problem` (the task,
possibly changed since the walk began, bound to the scorer and the translation model):

    problem = Problem(task, scorer, tm)
    full = astar(problem)                                   # the plan from the start
    state = PlanState.from_plan_prefix(full, k)             # after executing poses w_1 .. w_{k+1}
    rest = replan(state, problem)                           # == full.tokens[k:] (A*, task unchanged)
    new = Problem(changed_task, scorer, tm)                 # the scene changed (a window ends early)
    rest = replan(state, new, previous=problem)             # reuses what the change left valid
    walk = splice(full, k, rest)                            # executed prefix + re-plan, from 0 m
    assert validate(walk, changed_task, translation=tm, scorer=scorer) == []

The result continues the executed prefix without a jump: its first pose is the current pose at
``state.position_m`` (``plan.start_m``), its steps' ``distance_m`` continue from there, its first
step's probability is conditioned on the whole history, and a limb held on into it keeps the hold
it has used (constraint 3 counts from where the contact began, before the re-plan).

What is reused across re-plans of one problem (one scene): the admissible bound (built once, for
the positions from the earliest re-plan on; ``previous``: a changed scene reuses the old scene's
model bound and the rows of its dynamic programme wherever the two tasks agree from there to the
end of the walk), the model's rows per state, and with ``learn=True`` (A*) the lower bounds that
earlier searches proved: after a search of optimum C*, every state s it expanded at cost g(s) has
cost to go >= C* - g(s) (a path through s costs at least C*), so max(h, C* - g) is admissible for
any later search of the same problem (Adaptive A*, Koenig and Likhachev 2005); re-plans along a
plan already found then follow it with no detour. A changed task is another Problem, whose
learned values start empty.
"""

from __future__ import annotations

import dataclasses
import math
import time
import types
from dataclasses import dataclass, field
from typing import Mapping

from motionlm.errors import ConfigError, InvalidRecordError, NoPlanFound, TaskError, UnknownTokenError
from motionlm.planning.options import AStarOptions, BeamOptions
from motionlm.planning.plan import Plan
from motionlm.planning.search import (_NO_HOLD, _POPCOUNT, INF, MAX_CONTEXT, Heuristic, Problem, _astar_run, _beam_run,
                                      _extend_slip, _Node, _Search, build_heuristic)
from motionlm.planning.task import LIMB_BIT, LIMB_ORDER, POSITION_TOL_M, token_mask

_ASTAR, _BEAM = AStarOptions(), BeamOptions()


@dataclass(frozen=True, kw_only=True)
class PlanState:
    """Where the walk stands: re-plan from here.

    history: the poses executed since the start of the walk, w_1 .. w_k, oldest first, the last
    one the current pose (at least the current pose; an n-gram needs only its last order - 1, but
    fewer than that are read as following ``<s>``). position_m: the CoM position of the current
    pose along the walk (m). hold_m: for every limb in contact in the current pose, the distance
    (m) it has held this contact so far (0 for a contact made by the current pose); limbs not in
    contact are absent. slip_m (for a task with ``max_slip_m``): for limbs in contact, the
    (min, max) world x (m along the walk) the poses of the current hold put the contact at
    (:mod:`motionlm.planning.slip`; :meth:`from_plan_prefix` fills it given the problem); a limb
    in contact without an entry starts its interval at the current pose (the part of the hold
    already executed is then not counted against the limit). Refused with TaskError: an empty
    history, an unknown pose, a negative or non-finite position or hold, holds that do not match
    the current pose's contacts, a slip interval for a free limb or with min > max.
    """

    history: tuple[str, ...]
    position_m: float
    hold_m: Mapping[str, float] = field(default_factory=dict)
    slip_m: Mapping[str, tuple[float, float]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        hist = tuple(self.history)
        if not hist:
            raise TaskError("PlanState.history is empty; it must end with the current pose")
        try:
            masks = [token_mask(t) for t in hist]
        except UnknownTokenError as exc:
            raise TaskError(f"PlanState.history: {exc}") from None
        object.__setattr__(self, "history", hist)
        x = self.position_m
        if not isinstance(x, (int, float)) or not math.isfinite(x) or x < 0:
            raise TaskError(f"PlanState.position_m must be a finite number >= 0 (m along the walk), got {x!r}")
        object.__setattr__(self, "position_m", float(x))
        holds = dict(self.hold_m)
        contact = {limb for limb in LIMB_ORDER if masks[-1] & LIMB_BIT[limb]}
        if set(holds) != contact:
            raise TaskError(f"PlanState.hold_m gives holds for {sorted(holds)}, the current pose {hist[-1]} is in "
                            f"contact with {sorted(contact)}: give one hold (m, 0 for a new contact) per limb in contact")
        for limb, v in holds.items():
            if not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
                raise TaskError(f"PlanState.hold_m[{limb}] must be a finite number >= 0 (m), got {v!r}")
            holds[limb] = float(v)
        object.__setattr__(self, "hold_m", types.MappingProxyType(holds))
        slips = {}
        for limb, iv in dict(self.slip_m).items():
            if limb not in contact:
                raise TaskError(f"PlanState.slip_m gives an interval for {limb}, which the current pose {hist[-1]} does "
                                f"not hold (in contact: {sorted(contact)})")
            try:
                lo, hi = (float(v) for v in iv)
            except (TypeError, ValueError):
                raise TaskError(f"PlanState.slip_m[{limb}] must be (min_m, max_m), got {iv!r}") from None
            if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
                raise TaskError(f"PlanState.slip_m[{limb}] must be finite with min <= max (m), got {iv!r}")
            slips[limb] = (lo, hi)
        object.__setattr__(self, "slip_m", types.MappingProxyType(slips))

    @property
    def token(self) -> str:
        """The current pose."""
        return self.history[-1]

    @classmethod
    def from_plan_prefix(cls, plan: Plan, k: int, *, problem: Problem | None = None) -> "PlanState":
        """The state after executing ``plan.tokens[:k + 1]`` (k = 0: the start pose, nothing else done).

        ``plan`` is a plan from the start of the walk (``start_m`` 0); for a walk re-planned on the
        way, :func:`splice` the executed prefix and the re-plan first. ``problem``: one built with
        the catalogue's representatives fills ``slip_m`` (where the executed poses of each hold put
        its contact); without it, ``slip_m`` is empty."""
        if plan.start_m != 0:
            raise ConfigError(f"PlanState.from_plan_prefix: the plan starts at {plan.start_m} m, not at the start of "
                              "the walk; splice(executed, k, replanned) gives the whole walk")
        if not isinstance(k, int) or not 0 <= k < len(plan.tokens):
            raise ConfigError(f"PlanState.from_plan_prefix: k must be an int in 0..{len(plan.tokens) - 1} "
                              f"(the index of the current pose), got {k!r}")
        x = plan.positions_m()
        masks = [token_mask(t) for t in plan.tokens[:k + 1]]
        table = problem.contact_x if problem is not None else None
        holds, slips = {}, {}
        for i, limb in enumerate(LIMB_ORDER):
            bit = LIMB_BIT[limb]
            if masks[k] & bit:
                j = k
                while j > 0 and masks[j - 1] & bit:
                    j -= 1
                holds[limb] = x[k] - x[j]
                if table is not None:
                    ids = [problem.vocab.get(t) for t in plan.tokens[j:k + 1]]
                    if all(t is not None and table[t] is not None for t in ids):
                        cx = [x[j + q] + table[t][i] for q, t in enumerate(ids)]
                        slips[limb] = (min(cx), max(cx))
        return cls(history=tuple(plan.tokens[:k + 1]), position_m=x[k], hold_m=holds, slip_m=slips)


def splice(executed: Plan, k: int, continuation: Plan) -> Plan:
    """The walk as executed then re-planned: ``executed``'s poses w_1 .. w_{k+1} followed by the
    ``continuation`` (a :func:`replan` from :meth:`PlanState.from_plan_prefix` (executed, k)), a
    Plan from 0 m (validate it against the task now in force). InvalidRecordError where the
    continuation does not start at executed's pose k and its position."""
    if not 0 <= k < len(executed.tokens):
        raise InvalidRecordError(f"splice: k must be in 0..{len(executed.tokens) - 1}, got {k}")
    x = executed.positions_m()[k]
    if continuation.tokens[0] != executed.tokens[k] or abs(continuation.start_m - x) > 1e-9:
        raise InvalidRecordError(f"splice: the continuation starts with {continuation.tokens[0]} at "
                                 f"{continuation.start_m} m, the executed pose {k} is {executed.tokens[k]} at {x} m")
    steps = executed.steps[:k] + continuation.steps
    steps = tuple(dataclasses.replace(s, index=i) for i, s in enumerate(steps, start=1))
    return dataclasses.replace(continuation, tokens=executed.tokens[:k + 1] + continuation.tokens[1:], steps=steps,
                               start_log10_prob=executed.start_log10_prob, start_penalty=executed.start_penalty,
                               start_m=executed.start_m)


def replan_bound(problem: Problem, state: PlanState, *, heuristic: str = _ASTAR.heuristic,
                 max_heuristic_states: int = _ASTAR.max_heuristic_states, cell_m: float = _ASTAR.cell_m,
                 context: int = _ASTAR.context, previous: Problem | None = None) -> Heuristic | None:
    """The admissible bound a re-plan from ``state`` uses: one the problem already keeps when it
    covers the state's position and context, else built (for positions >= the state's; from
    ``previous``'s bound of the same parameters where the scene changed) and kept by the problem.
    Time this call for the cost of a scene change."""
    if heuristic == "none":
        return None
    scorer = problem.scorer
    ids = _history_ids(problem, state)
    base = (heuristic, max_heuristic_states, cell_m, context)
    for key, h in problem.heuristics.items():
        if key[:4] == base and (len(key) == 4 or key[4] <= state.position_m) and \
                (h.lm_costs is None or tuple(_last_ids(ids)[-h.context:]) in h._ctx):
            return h
    prev = None
    if previous is not None:
        for key, h in previous.heuristics.items():
            if key[:4] == base and (prev is None or h.from_m < prev.from_m):
                prev = h
    h = build_heuristic(problem, heuristic, max_states=max_heuristic_states, cell_m=cell_m, context=context,
                        from_m=state.position_m, previous=prev)
    last = _last_ids(ids)
    if h is not None and h.lm_costs is not None and tuple(last[-h.context:]) not in h._ctx:
        # a history the enumeration from <s> start never meets (another task's prefix): seed it there
        s = scorer.initial_state()
        for i in ids:
            s = scorer.advance(s, i)
        h = build_heuristic(problem, heuristic, max_states=max_heuristic_states, cell_m=cell_m, context=context,
                            from_m=state.position_m, seeds=((s, tuple(last[-context:])),))
    return h


def replan(state: PlanState, problem: Problem, *, strategy: str = "astar", learn: bool = True,
           previous: Problem | None = None, **options) -> Plan:
    """Plan the rest of the walk of ``problem`` from ``state`` (see the module docstring).

    strategy: 'astar' (exact; options ``heuristic``, ``max_iterations``, ``time_limit_s``,
    ``max_heuristic_states``, ``cell_m``, ``context`` as :func:`~motionlm.planning.search.astar`)
    or 'beam' (those and ``width``). learn (A*): use and extend the problem's learned bounds.
    previous: the Problem of the scene before a change, whose bound lends what stays valid.

    Returns a Plan whose w_1 is the current pose at ``start_m = state.position_m``;
    ``start_log10_prob`` is log10 P(current pose | the history before it), ``start_penalty`` its
    penalty under the problem's task, ``stats.cost_lower_bound`` the certified bound of the
    continuation's cost (A*: its own cost). Raises TaskError where the state contradicts the task
    (a pose outside the vocabulary, a limb in contact that the task does not allow at the position,
    a hold already over its limit), NoPlanFound (with ``reason``) where no continuation exists or
    the budget is spent.
    """
    if strategy not in ("astar", "beam"):
        raise ConfigError(f"replan: strategy must be 'astar' or 'beam', got {strategy!r}")
    defaults = _ASTAR if strategy == "astar" else _BEAM
    known = {"heuristic", "max_iterations", "time_limit_s", "max_heuristic_states", "cell_m", "context"} | (
        {"width"} if strategy == "beam" else set())
    unknown = set(options) - known
    if unknown:
        raise ConfigError(f"replan: unknown options {sorted(unknown)} for strategy {strategy}; known: {sorted(known)}")
    o = {name: options.get(name, getattr(defaults, name)) for name in known}
    t0 = time.perf_counter()
    h = replan_bound(problem, state, heuristic=o["heuristic"], max_heuristic_states=o["max_heuristic_states"],
                     cell_m=o["cell_m"], context=o["context"], previous=previous)
    s = _Search(problem, f"{strategy}(replan)", max_iterations=o["max_iterations"], time_limit_s=o["time_limit_s"],
                heuristic=h, rows_cache=problem.rows_cache)
    s.heuristic_time_s = s.t0 - t0
    hf = h if h is not None else (lambda last, pos: 0.0)
    start = _start_node(s, state)
    if hf(start.last_ids, start.pos_m) == INF:
        task = problem.task
        raise NoPlanFound(f"replan: from {state.token} at {state.position_m:.4f} m no chain of known transitions "
                          f"covers the rest of the {task.distance_m} m walk and ends in {task.end_token} with every "
                          "pose allowed where it stands (constraint 2)", reason="distance_unreachable")
    if strategy == "beam":
        width = o["width"]
        if not isinstance(width, int) or width < 1:
            raise ConfigError(f"planner.width must be an int >= 1, got {width!r}")
        return _beam_run(s, hf, start, width)
    return s.plan(_astar_run(s, hf, start, problem.learned if learn else None))


def _history_ids(problem: Problem, state: PlanState) -> list[int]:
    vocab = problem.vocab
    missing = [t for t in dict.fromkeys(state.history) if t not in vocab]
    if missing:
        raise TaskError(f"replan: the state's poses {missing} are not in the model's vocabulary of {len(vocab)} tokens")
    return [vocab.id(t) for t in state.history]


def _last_ids(ids: list[int]) -> tuple[int, ...]:
    return ((-1,) * MAX_CONTEXT + tuple(ids))[-MAX_CONTEXT:]


def _start_node(s: _Search, state: PlanState) -> _Node:
    """The search path standing in ``state``: its model state after the whole history, its cost the
    current pose's (-log10 P(pose | history before) + its penalty here), holds begun where they began."""
    p = s.p
    ids = _history_ids(p, state)
    scorer = p.scorer
    lm = scorer.initial_state()
    for i in ids[:-1]:
        lm = scorer.advance(lm, i)
    lp = float(s.rows([lm])[0][ids[-1]])
    if lp == -INF:
        raise TaskError(f"replan: the model gives the current pose {state.token} probability 0 after its history")
    tid, x = ids[-1], state.position_m
    m = int(p.mask[tid])
    allowed = p.allowed(x)
    if m & ~allowed or not p.usable[tid]:
        limbs = [limb for limb in LIMB_ORDER if m & LIMB_BIT[limb] & ~allowed]
        raise TaskError(f"replan: the current pose {state.token} at {x:.4f} m uses {limbs or 'a limb'}, which task "
                        f"{p.task.name or '(unnamed)'} does not allow there (constraint 2); the robot must leave "
                        "that contact before the task can be planned")
    holds = []
    for i, limb in enumerate(LIMB_ORDER):
        if m & (1 << i):
            used = state.hold_m[limb]
            if used > p.max_hold[i] + POSITION_TOL_M:
                raise TaskError(f"replan: {limb} has held its contact for {used:.4f} m, over the task's limit of "
                                f"{p.max_hold[i]} m (constraint 3)")
            holds.append(x - used)
        else:
            holds.append(_NO_HOLD)
    slip = None
    if p.max_slip is not None:
        given = tuple(state.slip_m.get(limb) if m & (1 << i) else None for i, limb in enumerate(LIMB_ORDER))
        slip = _extend_slip(given, p.contact_x[tid], x, m, p.max_slip)
        if slip is None:
            wide = {limb: iv for limb, iv in state.slip_m.items()
                    if max(iv[1], p.contact_x_m(tid, x, LIMB_ORDER.index(limb))) -
                    min(iv[0], p.contact_x_m(tid, x, LIMB_ORDER.index(limb))) > p.max_slip + POSITION_TOL_M}
            raise TaskError(f"replan: the hold of {sorted(wide)} already slips more than the task's max_slip_m="
                            f"{p.max_slip} m (its poses put the contact at {wide} and the current pose {state.token} "
                            "elsewhere): the robot must leave that contact before the task can be planned")
    pen = p.weight * _POPCOUNT[allowed & ~m & 15]
    node = _Node(-lp + pen, x, tid, scorer.advance(lm, tid), tuple(holds), None, lp, pen, 0.0, False, slip)
    node.last_ids = _last_ids(ids)
    return node


__all__ = ["PlanState", "replan", "replan_bound", "splice"]
