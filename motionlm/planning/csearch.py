"""A* in C over the model's enumerated state graph: the same search as ``search._astar_run``, faster.

For a scorer whose states can be enumerated (the n-gram models), the (model state, last poses)
pairs reachable from ``<s> start`` along known transitions form a finite graph. :func:`model_graph`
enumerates it once (the walk of :func:`~motionlm.planning.search.optimistic_lm_costs`) into compact
arrays; the search loop of :func:`~motionlm.planning.search.astar` then runs in C
(``motionlm/planning/_csearch.c``) over those arrays and the problem's successor tables, and
Python builds the same :class:`~motionlm.planning.plan.Plan` from the goal path it returns.

The C loop computes exactly what ``_astar_run`` computes: the same f = cost + h (h read from the
:class:`~motionlm.planning.search.Heuristic`'s table with its cell arithmetic), the same
tie-breaking (f, then -position, then insertion order), the same constraints (allowed masks, hold
limits, ``Task.max_slip_m``), the same merge key, goal test, budgets, NoPlanFound reasons and
SearchStats counts: plans equal to the last bit.

``search._astar_compiled`` drives it and returns None (``astar`` then runs the Python loop
unchanged) where the C path does not apply: ``USE_C`` is False (tests compare the two paths), the
heuristic is not a ``Heuristic`` with a model bound
(``heuristic='none'`` or ``'penalty'``, or a scorer whose states could not be enumerated: a neural
model), the walk is longer than ``_MAX_DISTANCE_M`` (the C key rounding's range), or the scorer's
initial state recurs in the graph. Re-planning (``replan``, with its ``learned`` bounds and shared
``rows_cache``) always runs in Python. This module imports nothing of the planner (search.py
imports it): it sees a Problem, a Heuristic and a start path through their attributes. It also
keeps the one cache of what the Problems of one model share (:func:`shared`: this graph, the
bound's model costs and its graph, ``search.clear_shared_bounds`` empties it).

Good: astar(problem)                       # the C loop when the model bound applies
      csearch.USE_C = False; astar(problem)  # the Python loop (the same plan, slower)
"""

from __future__ import annotations

import math
import weakref
from collections import OrderedDict
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Callable
from typing import Any, Hashable

import numpy as np

try:  # compiled at install (pyproject's ext-modules), like the bound's _cbound
    from motionlm.planning import _csearch
except ImportError as e:  # pragma: no cover - a checkout whose extension was never built
    raise ImportError("the planner's compiled search loop (motionlm/planning/_csearch.c) is not built: reinstall the "
                      "package from its folder (pip install -e '.[test]', which needs a C compiler), or build it in "
                      "place: python -c 'from setuptools import setup; setup()' build_ext --inplace") from e

#: False forces the Python loop (the tests compare both paths)
USE_C = True
#: the longest walk the C loop takes (its merge key rounds positions below 1e6 m exactly)
_MAX_DISTANCE_M = 1e5
#: the most search paths one C search stores (about 350 bytes each: 3.5 GB), a memory budget the
#: Python loop does not have (it would need hours to fill it); NoPlanFound(reason='budget') beyond
MAX_SEARCH_NODES = 10_000_000
#: the most graph nodes enumerated (the bound's own enumeration is capped by max_heuristic_states)
_MAX_GRAPH_NODES = 2_000_000
#: what the Problems of one model share (:func:`shared`): key -> (weak references, pinned objects,
#: value), oldest first
_SHARED: "OrderedDict[tuple, tuple]" = OrderedDict()
#: the most values it keeps (then the oldest goes)
_SHARED_MAX = 16
_MISSING = object()

_INF = math.inf


def shared_get(weak: tuple, pinned: tuple, key: tuple) -> object:
    """The value :func:`shared_put` stored for the same ``weak`` objects (alive, the same objects),
    the same ``pinned`` objects (compared by identity) and an equal ``key``; ``_MISSING`` when none."""
    try:
        hit = _SHARED.get(tuple(id(o) for o in weak + pinned) + key)
    except TypeError:  # a key that does not hash (a re-plan's seeds holding a neural state)
        return _MISSING
    if hit is None or not all(r() is o for r, o in zip(hit[0], weak)) or \
            not all(a is b for a, b in zip(hit[1], pinned)):
        return _MISSING
    _SHARED.move_to_end(tuple(id(o) for o in weak + pinned) + key)
    return hit[2]


def shared_put(weak: tuple, pinned: tuple, key: tuple, value: object) -> None:
    """Keep ``value`` for :func:`shared_get`: ``weak`` objects by weak reference (a dropped model
    frees its entries at the latest when it is pushed out), ``pinned`` ones held; the oldest entry
    goes beyond ``_SHARED_MAX``. Objects that take no weak reference, or a key that does not
    hash, are not kept."""
    try:
        refs = tuple(weakref.ref(o) for o in weak)
        _SHARED[tuple(id(o) for o in weak + pinned) + key] = (refs, pinned, value)
    except TypeError:
        return
    while len(_SHARED) > _SHARED_MAX:
        _SHARED.popitem(last=False)


def shared(weak: tuple, pinned: tuple, key: tuple, make: Callable[[], object]) -> object:
    """``make()``, computed once per process for the same ``weak`` objects (the scorer and the
    translation model: held by weak reference), the same ``pinned`` objects (held, compared by
    identity: a refitted translation model, whose table is a new dict, misses) and an equal
    ``key``. What every task of one scene shares: the model's state graph, the bound's model
    costs and its graph; a new Problem of that model pays only its own tables and the DP."""
    hit = shared_get(weak, pinned, key)
    if hit is _MISSING:
        hit = make()
        shared_put(weak, pinned, key, hit)
    return hit


def is_shared(value: object) -> bool:
    """Whether ``value`` itself is kept by :func:`shared` (what may key another shared value)."""
    return any(entry[2] is value for entry in _SHARED.values())


def clear_shared() -> None:
    """Forget everything :func:`shared` keeps (the next Problem of every model enumerates and
    builds again: what a fresh process pays)."""
    _SHARED.clear()


@dataclass(frozen=True, eq=False)
class ModelGraph:
    """The reachable (model state, last ``context`` pose ids) pairs of a problem's scorer and
    transitions, node 0 = (state after ``<s> start``, (-1, .., start)); -1 pads ``<s>``.

    keys: (N,) the (model state, context tuple) of each node; states: the distinct model states,
    ``node_state`` (N,) int32 indexes them; node_token (N,) int32: the node's last pose id;
    node_off (N + 1,) int64: node n's edges are ``node_off[n]:node_off[n + 1]``, one per
    successor of its last pose in ``Problem.succ`` order; edge_lp (E,) float64: log10 P(successor |
    node's state) (-inf: impossible); edge_next (E,) int32: the node after it (-1 where -inf).
    """

    context: int
    keys: list
    states: list
    state_index: dict
    node_state: np.ndarray
    node_token: np.ndarray
    node_off: np.ndarray
    edge_lp: np.ndarray
    edge_next: np.ndarray


def model_graph(problem: Any, *, context: int = 3, max_nodes: int = _MAX_GRAPH_NODES) -> ModelGraph | None:
    """The model-state graph of ``problem`` (:class:`ModelGraph`); None when it has more than
    ``max_nodes`` nodes (a model whose states do not merge).

    It depends on the scorer, the translation model (which transitions exist: its table is
    pinned, so a model refitted in place misses), the start pose, the usable limbs and ``context``
    only: kept in ``problem.model_graphs`` and shared with every Problem of the same model through
    :func:`shared_get` / :func:`shared_put`. What is kept is a graph or, where the enumeration
    stopped at its limit, that limit: a graph of n nodes answers every ``max_nodes >= n``, a limit
    L every ``max_nodes <= L``; anything else enumerates again.
    """
    key = ("graph", context)
    weak, pinned = (problem.scorer, problem.translation), (problem.translation.translations_,)
    shared_key = ("model_graph", problem.start_id, problem.usable.tobytes(), context)
    hit = problem.model_graphs.get(key, _MISSING)
    if hit is _MISSING:
        hit = shared_get(weak, pinned, shared_key)
    if isinstance(hit, ModelGraph) and len(hit.keys) <= max_nodes:
        graph = problem.model_graphs[key] = hit
    elif isinstance(hit, ModelGraph) or (isinstance(hit, int) and max_nodes <= hit):
        return None
    else:
        graph = enumerate_graph(problem, context, max_nodes)
        hit = graph if graph is not None else max_nodes
        shared_put(weak, pinned, shared_key, hit)
        problem.model_graphs[key] = hit
    return graph


def enumerate_graph(problem: Any, context: int, max_nodes: int, seeds: tuple = ()) -> ModelGraph | None:
    """The graph of the (model state, last ``context`` pose ids) pairs reachable from ``<s> start``
    and from every pair of ``seeds`` (a re-plan's current state), breadth-first, one batched
    ``logprobs`` call per layer's new states; None beyond ``max_nodes`` nodes. Not cached (what
    :func:`model_graph` keeps is this without seeds)."""
    scorer = problem.scorer
    s0 = scorer.advance(scorer.initial_state(), problem.start_id)
    start = (s0, (-1,) * (context - 1) + (problem.start_id,))
    keys: list[tuple[Hashable, tuple[int, ...]]] = list(dict.fromkeys([start] + [(s, tuple(c)) for s, c in seeds]))
    index = {k: i for i, k in enumerate(keys)}
    tok_off, flat_b, _ = problem.successor_arrays()
    succ_b = [flat_b[tok_off[a]:tok_off[a + 1]] for a in range(len(tok_off) - 1)]
    state_index: dict[Hashable, int] = {}
    states: list[Hashable] = []
    rows: dict[Hashable, np.ndarray] = {}
    advanced: dict[tuple, Hashable] = {}
    node_state: list[int] = []
    node_off, edge_lp, edge_next = [0], [], []
    done = 0
    while done < len(keys):
        end = len(keys)
        new = [s for s in dict.fromkeys(k[0] for k in keys[done:end]) if s not in rows]
        for i in range(0, len(new), 1024):
            chunk = new[i:i + 1024]
            for s, row in zip(chunk, scorer.logprobs(chunk)):
                rows[s] = np.asarray(row, dtype=np.float64)
        for n in range(done, end):
            s, ctx = keys[n]
            sid = state_index.get(s)
            if sid is None:
                sid = state_index[s] = len(states)
                states.append(s)
            node_state.append(sid)
            bs = succ_b[ctx[-1]]
            lps = rows[s][bs].tolist()
            edge_lp.extend(lps)
            tail = ctx[1:]
            for b, lp in zip(bs.tolist(), lps):
                if lp == -_INF:
                    edge_next.append(-1)
                    continue
                nxt = advanced.get((s, b))
                if nxt is None:
                    nxt = advanced[(s, b)] = scorer.advance(s, b)
                k = (nxt, tail + (b,))
                j = index.get(k)
                if j is None:
                    if len(keys) >= max_nodes:
                        return None
                    j = index[k] = len(keys)
                    keys.append(k)
                edge_next.append(j)
            node_off.append(len(edge_lp))
        done = end
    return ModelGraph(context=context, keys=keys, states=states, state_index=state_index,
                      node_state=np.array(node_state, dtype=np.int32),
                      node_token=np.array([c[-1] for _, c in keys], dtype=np.int32),
                      node_off=np.array(node_off, dtype=np.int64), edge_lp=np.array(edge_lp, dtype=np.float64),
                      edge_next=np.array(edge_next, dtype=np.int32))


class LMCosts(Mapping):
    """The bound's model costs, ``(context, b) -> min -log10 P(b | state)`` (what
    ``search.optimistic_lm_costs`` returns), held as arrays in sorted key order: ``table_keys``
    (M, context + 1) int64 (the context's pose ids, then b) and ``table_costs`` (M,) float64,
    which the bound's graph reads directly; read-only. As a mapping (equal to the dict of the
    same pairs) it builds that dict on first use: a cold bound never needs it."""

    __slots__ = ("table_keys", "table_costs", "_dict")

    def __init__(self, keys: np.ndarray, costs: np.ndarray) -> None:
        self.table_keys, self.table_costs, self._dict = keys, costs, None
        keys.flags.writeable = costs.flags.writeable = False

    def _as_dict(self) -> dict:
        if self._dict is None:
            k = self.table_keys
            self._dict = dict(zip(zip(map(tuple, k[:, :-1].tolist()), k[:, -1].tolist()), self.table_costs.tolist()))
        return self._dict

    def __getitem__(self, key):
        return self._as_dict()[key]

    def __iter__(self):
        return iter(self._as_dict())

    def __len__(self) -> int:
        return len(self.table_costs)

    def __repr__(self) -> str:
        return f"LMCosts({len(self)} (context, pose) pairs)"


def lm_costs_of(problem: Any, graph: ModelGraph) -> LMCosts:
    """min over the graph's nodes with context c of -log10 P(b | node's state), per (c, b) with a
    possible b: the bound's model costs (``search.optimistic_lm_costs``) from the one enumeration."""
    n_edges = np.diff(graph.node_off)
    E = int(graph.node_off[-1])
    src = np.repeat(np.arange(len(graph.keys)), n_edges)
    lp = graph.edge_lp
    ok = lp != -_INF
    # the edges' successor ids, node by node in Problem.succ order
    tok_off, succ_b, _ = problem.successor_arrays()
    b = succ_b[np.repeat(tok_off[graph.node_token] - graph.node_off[:-1], n_edges) + np.arange(E)] if E \
        else np.zeros(0, np.int64)
    ctx_id: dict[tuple[int, ...], int] = {}
    node_ctx = np.array([ctx_id.setdefault(c, len(ctx_id)) for _, c in graph.keys], dtype=np.int64)
    V = len(problem.vocab)
    pair = node_ctx[src[ok]] * V + b[ok]
    best = np.full(len(ctx_id) * V, _INF)
    np.minimum.at(best, pair, -lp[ok])
    ctxs = np.array(list(ctx_id), dtype=np.int64).reshape(len(ctx_id), graph.context)
    hit = np.flatnonzero(best < _INF)
    keys = np.column_stack([ctxs[hit // V], hit % V]) if len(hit) else np.zeros((0, graph.context + 1), np.int64)
    order = np.lexsort(keys.T[::-1]) if len(keys) else np.zeros(0, np.int64)  # sorted by (context, b)
    return LMCosts(np.ascontiguousarray(keys[order]), best[hit][order])


def _successor_tables(problem: Any) -> tuple:
    """The problem's successors as flat arrays in ``Problem._expand`` order (kept on the problem):
    (tok_off (V + 1,), translation (S,), estimated (S,), mask, keep mask, begin mask (S,) int32,
    contact offsets (V * 4,) float64, NaN for a token without one)."""
    tables = problem.model_graphs.get("successors")
    if tables is not None:
        return tables
    flat = [e for lst in problem._expand for e in lst]
    tok_off, _, t = problem.successor_arrays()  # _expand is succ's order
    est = [bool(e[2]) for e in flat]
    mask = np.array([e[3] for e in flat], dtype=np.int32)
    keep = np.array([sum(1 << i for i in e[4]) for e in flat], dtype=np.int32)
    begin = np.array([e[5] for e in flat], dtype=np.int32)
    contact = np.full((len(problem.vocab), 4), np.nan)
    for i, row in enumerate(problem.contact_x or ()):
        if row is not None:
            contact[i] = row
    allowed = problem.allowed.arrays + (int(problem.allowed.before),)
    tables = problem.model_graphs["successors"] = (tok_off, t, est, mask, keep, begin, contact.reshape(-1), allowed)
    return tables


def _bound_contexts(problem: Any, graph: ModelGraph, h: Any) -> np.ndarray:
    """(N,) int32: per graph node the column of ``h.H`` its context reads (-1: h = inf), kept per
    bound in ``problem.model_graphs``."""
    cache = problem.model_graphs.setdefault("bound_contexts", {})
    hit = cache.get(id(h))
    if hit is not None and hit[0] is h:
        return hit[1]
    c = h.context
    cols = np.array([h._ctx.get(ctx[-c:], -1) for _, ctx in graph.keys], dtype=np.int32)
    cache[id(h)] = (h, cols)  # h kept alive with it: its id cannot be reused
    return cols


def applies(problem: Any) -> bool:
    """Whether the C loop may search ``problem`` (its bound aside): on, built, and a walk within
    the key rounding's range."""
    return USE_C and problem.distance_m <= _MAX_DISTANCE_M


def run(problem: Any, graph: ModelGraph, heuristic: Any, start: Any, *, max_iterations: int, time_left_s: float
        ) -> tuple[int, tuple[int, int, int, int], list[tuple] | None]:
    """One A* of ``problem`` (a :class:`~motionlm.planning.search.Problem`) in C over ``graph``
    from the start path ``start`` (``_Search.start()``) with the bound ``heuristic`` (a
    :class:`~motionlm.planning.search.Heuristic` with a model bound, context ``graph.context``).

    Returns (status, (iterations, expansions, slip_rejected, distinct model states expanded),
    path): status 0 goal, 1 frontier exhausted, 2 iteration budget, 3 time budget, 4 node budget
    (:data:`MAX_SEARCH_NODES`); path: the goal path (or the last path expanded; None when none
    was) after the start, as (token id, model state, translation_m, estimated, cost, position_m,
    log10_prob, penalty) per step."""
    tok_off, t, est, mask, keep, begin, contact, (bps, at, between, before) = _successor_tables(problem)
    cols = _bound_contexts(problem, graph, heuristic)
    H = np.ascontiguousarray(heuristic.H, dtype=np.float64)  # (K + 1, contexts): no copy where it is already
    hold = np.array(start.hold_start_m, dtype=np.float64)
    slip = np.full(8, np.nan)
    if start.slip is not None:
        for i, iv in enumerate(start.slip):
            if iv is not None:
                slip[2 * i:2 * i + 2] = iv
    max_slip = -1.0 if problem.max_slip is None else float(problem.max_slip)
    status, iterations, expansions, slip_rejected, states_expanded, path = _csearch.astar(
        graph.node_token, graph.node_state, cols, graph.node_off, graph.edge_lp, graph.edge_next,
        tok_off, t, mask, keep, begin, contact, bps, at, between, before,
        np.array(problem.max_hold, dtype=np.float64), float(problem.weight), max_slip, int(problem.end_id),
        float(problem.distance_m), H, H.shape[1], heuristic.K, float(heuristic.cell_m), 0, float(start.cost),
        float(start.log10_prob), float(start.penalty), hold, slip, int(max_iterations), int(MAX_SEARCH_NODES),
        float(time_left_s), len(graph.states))
    steps = None
    if path is not None:
        steps = [(int(graph.node_token[g]), graph.states[graph.node_state[g]], float(t[si]), est[si], cost, pos, lp, pen)
                 for g, si, cost, pos, lp, pen in path[1:]]
    return status, (iterations, expansions, slip_rejected, states_expanded), steps


__all__ = ["MAX_SEARCH_NODES", "ModelGraph", "USE_C", "applies", "clear_shared", "enumerate_graph", "is_shared", "LMCosts", "lm_costs_of", "model_graph", "run", "shared", "shared_get",
           "shared_put"]
