"""Pose-sequence search: argmax_W log10 P(W) - penalty(W) under the paper's constraints 1-4.

Three strategies over one objective, for any Scorer (the planner sees models only through
motionlm.lm.scoring.Scorer):

- :func:`best_first`: Algorithm 1 as written. A heap of paths; each iteration takes the best path,
  prunes (every ``prune_period`` iterations) the paths more than ``prune_thresh_m`` behind it,
  returns it if it covers the distance and ends in the end pose, else expands it by every
  successor allowed where it would stand. ``iterations`` is the paper's ``i`` at return.
  ``prune_period=0`` disables pruning: an exhaustive uniform-cost search, hence exact.
- :func:`astar`: the same search with f = cost + h, h an admissible lower bound on the cost to go
  (:class:`Heuristic`), duplicate search states merged, no pruning: exact.

A heuristic belongs to one :class:`Problem`: :func:`build_heuristic` builds it and keeps it in the
problem's ``heuristics`` (so repeated searches of one problem build it once); ``astar`` and
``beam`` take a kind ('auto', ...) or a :class:`Heuristic` already built for the problem.
- :func:`beam`: width-k search that scores the whole frontier with one batched ``logprobs`` call
  per step and keeps the k best by f = cost + h; for models whose per-call cost is high.

Cost of a path = -log10 P(W) + penalty(W) >= 0 and grows along a path, so minimising it is
expression (1). A path expands only by transitions the translation model knows (observed, or
geometrically estimated when enabled).

Search state (what a path's future depends on): the model state, the last pose, the position and,
per limb in contact, where its current contact began (constraint 3); with ``Task.max_slip_m``, also
per limb in contact the (min, max) of the world x its hold's poses put the contact at
(:mod:`motionlm.planning.slip`): equal states have equal futures, so merging them keeps A* exact.
"""

from __future__ import annotations

import bisect
import heapq
import math
import time
from typing import Callable, Hashable, Mapping, Sequence

import numpy as np

from motionlm.errors import ConfigError, NoPlanFound, TaskError, UnknownTokenError
from motionlm.lm.scoring import BOS, EOS, UNK, Scorer
try:
    from motionlm.planning import _cbound
except ImportError as e:  # pragma: no cover - a checkout whose extension was never built
    raise ImportError("the planner's compiled bound (motionlm/planning/_cbound.c) is not built: reinstall the package "
                      "from its folder (pip install -e '.[test]', which needs a C compiler), or build it in place: "
                      "python -c 'from setuptools import setup; setup()' build_ext --inplace") from e
from motionlm.planning import csearch
from motionlm.planning.options import DEFAULT_CELL_M, MAX_CONTEXT, AStarOptions, BeamOptions, BestFirstOptions
from motionlm.planning.plan import Plan, PlanStep, SearchStats
from motionlm.planning.slip import contact_offsets_x_m
from motionlm.planning.task import LIMB_ORDER, NEUTRAL, POSITION_TOL_M, Task, token_mask
from motionlm.planning.translation import TranslationModel

# the defaults of the strategies' options (one place: motionlm.planning.options)
_ASTAR, _BEAM, _BEST_FIRST = AStarOptions(), BeamOptions(), BestFirstOptions()

INF = math.inf
#: the longest pose context the heuristic may condition on
_NO_HOLD = -1.0
_POPCOUNT = [bin(m).count("1") for m in range(16)]


# ---------------------------------------------------------------------------------------------
# the compiled problem


class _AllowedLookup:
    """allowed_mask(position) in O(log n): masks at every window bound and on the open pieces."""

    def __init__(self, task: Task) -> None:
        self.bps = list(task.breakpoints_m())
        self.at = [task.allowed_mask(b) for b in self.bps]
        mids = [(a + b) / 2 for a, b in zip(self.bps, self.bps[1:])] + [self.bps[-1] + 1.0]
        self.between = [task.allowed_mask(m) for m in mids]  # between[i]: (bps[i], bps[i+1])
        self.before = task.allowed_mask(self.bps[0] - 1.0)

        #: the same tables as arrays (bps float64, at and between int32), what :meth:`masks_at`
        #: and the compiled A* (motionlm.planning.csearch) read
        self.arrays = (np.array(self.bps, dtype=np.float64), np.array(self.at, dtype=np.int32),
                       np.array(self.between, dtype=np.int32))

    def __call__(self, p: float) -> int:
        i = bisect.bisect_left(self.bps, p - POSITION_TOL_M)
        if i < len(self.bps) and self.bps[i] - p <= POSITION_TOL_M:
            return self.at[i]
        return self.before if i == 0 else self.between[i - 1]

    def masks_at(self, p: np.ndarray) -> np.ndarray:
        """:meth:`__call__` for an array of positions (the same masks, int32)."""
        bps, at, between = self.arrays
        i = np.searchsorted(bps, p - POSITION_TOL_M, side="left")
        last = np.minimum(i, len(bps) - 1)
        on = (i < len(bps)) & (bps[last] - p <= POSITION_TOL_M)
        return np.where(on, at[last], np.where(i == 0, self.before, between[i - 1]))

    def masks_in(self, lo: float, hi: float) -> set[int]:
        """Every allowed mask taken at some position in [lo, hi]."""
        pts = [lo, hi] + [b for b in self.bps if lo < b < hi]
        pts.sort()
        pts += [(a + b) / 2 for a, b in zip(pts, pts[1:])]
        return {self(p) for p in pts}


class Problem:
    """A task bound to a scorer and a translation model: ids, successor lists, masks.

    Immutable after construction, apart from ``heuristics``: the heuristics
    :func:`build_heuristic` built for it, by (kind, max_states, cell_m, context), kept as long as
    the problem is, and re-planning's ``rows_cache`` and ``learned`` (values that only depend on
    the problem). Every search call keeps its frontier local.
    """

    def __init__(self, task: Task, scorer: Scorer, translation: TranslationModel, *,
                 representatives: Mapping[str, object] | None = None,
                 skeletons: Mapping[str, object] | None = None) -> None:
        """representatives, skeletons: the catalogue's ``representatives_`` and ``skeletons_``,
        the geometry of the slip constraint (:mod:`motionlm.planning.slip`); required when the task
        sets ``max_slip_m`` (ConfigError otherwise), unused by the search when it does not (a
        :class:`~motionlm.planning.replan.PlanState` then still gets its holds' slip from them)."""
        self.task, self.scorer, self.translation = task, scorer, translation
        vocab = scorer.vocab
        self.vocab = vocab
        self.scale = translation.scale(task.robot_height_m)
        usable = task.usable_limbs()
        for name in ("start_token", "end_token"):
            tok = getattr(task, name)
            if tok == NEUTRAL:
                raise TaskError(f"task {task.name or '(unnamed)'}: {name} is 'neutral'; resolve it first with "
                                "task.resolve_neutral(catalogue.representatives_)")
            if tok not in vocab:
                raise TaskError(f"task {task.name or '(unnamed)'}: {name} {tok!r} is not in the model's vocabulary "
                                f"of {len(vocab)} tokens")
            if tok not in translation.tokens_:
                raise TaskError(f"task {task.name or '(unnamed)'}: {name} {tok!r} has no known transition in the "
                                "translation model (the corpus never shows it next to another pose)")
        self.mask = np.zeros(len(vocab), dtype=np.int64)
        self.usable = np.zeros(len(vocab), dtype=bool)
        for i, tok in enumerate(vocab.tokens):
            if tok in (BOS, EOS, UNK):
                continue
            try:
                m = token_mask(tok)
            except UnknownTokenError:
                continue
            self.mask[i] = m
            self.usable[i] = (m & ~usable) == 0 and m != 0
        self.succ: list[list[tuple[int, float, bool]]] = [[] for _ in range(len(vocab))]
        for (a, b), t in translation.translations_.items():
            ia, ib = vocab.get(a), vocab.get(b)
            if ia is None or ib is None or not self.usable[ia] or not self.usable[ib]:
                continue
            self.succ[ia].append((ib, t * self.scale, translation.is_estimated(a, b)))
        for lst in self.succ:
            lst.sort()
        # the successors as the search expands them: (b, translation, estimated, mask of b, the
        # limbs b keeps in contact from a, the limbs b begins a contact with)
        m = [int(x) for x in self.mask]
        self._expand = [[(b, t, est, m[b], [i for i in range(4) if (m[a] & m[b]) >> i & 1], m[b] & ~m[a])
                         for b, t, est in lst] for a, lst in enumerate(self.succ)]
        self.start_id = vocab.id(task.start_token)
        self.end_id = vocab.id(task.end_token)
        self.distance_m = task.distance_m
        self.allowed = _AllowedLookup(task)
        self.max_hold = tuple(task.max_hold_m[limb] for limb in LIMB_ORDER)
        self.weight = task.penalty_per_unused_contact
        #: per token id, the (4,) forward offsets of LF, RF, LH, RH from the CoM (m; None: no
        #: representatives, or a usable token without one); max_slip: the task's, None when off
        self.contact_x: list[tuple[float, ...] | None] | None = None
        self.max_slip: float | None = task.max_slip_m
        if representatives is not None:
            self.contact_x = _contact_table(self, representatives, skeletons)
        elif self.max_slip is not None:
            raise ConfigError(f"task {task.name or '(unnamed)'} sets max_slip_m={self.max_slip}: the planner needs "
                              "the catalogue's representatives to see where each pose puts its contacts; pass "
                              "representatives=catalogue.representatives_ (and skeletons=catalogue.skeletons_)")
        self.heuristics: dict[tuple, Heuristic] = {}
        #: re-planning's caches (motionlm.planning.replan): model rows per state, and the lower bounds
        #: on the cost to go that earlier searches of this problem proved (Adaptive A*), per state
        self.rows_cache: dict[Hashable, list[float]] = {}
        self.learned: dict[tuple, float] = {}
        #: (model state, token id) -> the model state after it, shared by every search of the problem
        self.advance_cache: dict[tuple, Hashable] = {}
        #: the compiled A*'s arrays (motionlm.planning.csearch): the model graph per context, the
        #: successor tables, the bound's column per graph node
        self.model_graphs: dict[Hashable, object] = {}
        self._reachable: frozenset[int] | None = None
        self._succ_arrays: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    def successor_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``succ`` flattened (computed once): ``(tok_off (V + 1,) int64, b (S,) int64, t (S,)
        float64)``, token a's successors and translations being ``b[tok_off[a]:tok_off[a + 1]]``,
        in ``succ``'s order (by b), so ``a * V + b`` increases along the arrays."""
        if self._succ_arrays is None:
            tok_off = np.cumsum([0] + [len(lst) for lst in self.succ], dtype=np.int64)
            b = np.array([b for lst in self.succ for b, _, _ in lst], dtype=np.int64)
            t = np.array([t for lst in self.succ for _, t, _ in lst], dtype=np.float64)
            self._succ_arrays = (tok_off, b, t)
        return self._succ_arrays

    def contact_x_m(self, token_id: int, position_m: float, limb_index: int) -> float:
        """The world x (m along the walk) pose ``token_id`` at ``position_m`` puts limb
        LIMB_ORDER[limb_index]'s contact at (:mod:`motionlm.planning.slip`)."""
        return position_m + self.contact_x[token_id][limb_index]

    def reachable_tokens(self) -> frozenset[int]:
        """The token ids reachable from the start along known transitions (computed once: every
        search of the problem diagnoses it)."""
        if self._reachable is None:
            seen, stack = {self.start_id}, [self.start_id]
            while stack:
                a = stack.pop()
                for b, _, _ in self.succ[a]:
                    if b not in seen:
                        seen.add(b)
                        stack.append(b)
            self._reachable = frozenset(seen)
        return self._reachable


def _contact_table(problem: Problem, representatives: Mapping[str, object],
                   skeletons: Mapping[str, object] | None) -> list[tuple[float, ...] | None] | None:
    """Problem.contact_x: the slip geometry per token id, scaled like the translations. A usable
    token without a representative: ConfigError when the task sets max_slip_m, else None (the
    slip of holds is then unknown)."""
    offsets = contact_offsets_x_m(representatives, skeletons, problem.scale)
    vocab = problem.vocab
    missing = [tok for i, tok in enumerate(vocab.tokens) if problem.usable[i] and tok not in offsets]
    if missing:
        if problem.max_slip is None:
            return None
        raise ConfigError(f"task {problem.task.name or '(unnamed)'} sets max_slip_m: the representatives have no "
                          f"entry for the model's poses {missing[:8]}{' ...' if len(missing) > 8 else ''}; pass the "
                          "catalogue the model was trained with (catalogue.representatives_)")
    return [tuple(float(v) for v in offsets[tok]) if tok in offsets else None for tok in vocab.tokens]


# ---------------------------------------------------------------------------------------------
# the admissible heuristic


def optimistic_lm_costs(problem: Problem, *, max_states: int = 50_000, context: int = 3,
                        seeds: Sequence[tuple[Hashable, tuple[int, ...]]] = ()
                        ) -> Mapping[tuple[tuple[int, ...], int], float] | None:
    """min over reachable model states s of -log10 P(b | s), per (last ``context`` poses, next pose).

    Enumerates the (state, last poses) pairs reachable from ``<s> start`` (and from every
    (model state, last ``context`` pose ids) of ``seeds``: a re-plan's current state) along known
    transitions, one batched ``logprobs`` call per layer; poses before the start are -1 (``<s>``).
    Exact for finite-state models (n-grams, whose state is the shortest context); returns None
    when more than ``max_states`` pairs exist (a neural model's states never merge), and the
    caller falls back to a penalty-only bound. The mapping is a read-only
    :class:`~motionlm.planning.csearch.LMCosts` (arrays, a dict built only when it is read as one).
    """
    # the enumeration A*'s compiled loop searches (csearch.model_graph, shared per model); a
    # re-plan's, from its seeds too, is its own
    graph = (csearch.model_graph(problem, context=context, max_nodes=max_states) if not seeds
             else csearch.enumerate_graph(problem, context, max_states, tuple(seeds)))
    return None if graph is None else csearch.lm_costs_of(problem, graph)


def _min_penalty_rows(problem: Problem, pen_of_mask: np.ndarray, K: int, cell_m: float) -> np.ndarray:
    """(K + 1, V): row j + 1 the smallest penalty of each pose over the positions of remaining-distance
    cell j, row 0 over the done cell (position >= distance_m). Rows with the same set of allowed
    masks share one minimum (it changes only at window bounds). A cell with no window bound inside
    takes the masks at its two ends and its middle (what ``_AllowedLookup.masks_in`` takes there),
    looked up for every such cell at once; the few cells with a bound inside go through
    ``masks_in``."""
    look, D = problem.allowed, problem.distance_m
    by_masks: dict[frozenset[int], np.ndarray] = {}

    def row_of(masks: frozenset[int]) -> np.ndarray:
        r = by_masks.get(masks)
        if r is None:
            r = by_masks[masks] = np.min([pen_of_mask[m] for m in masks], axis=0)
        return r

    out = np.empty((K + 1, pen_of_mask.shape[1]))
    out[0] = row_of(frozenset(look.masks_in(D - POSITION_TOL_M, max(look.bps[-1], D) + 1.0)))
    j = np.arange(K)
    lo, hi = np.maximum(D - (j + 1) * cell_m, 0.0), D - j * cell_m
    bps = look.arrays[0]
    inside = np.searchsorted(bps, hi, side="left") - np.searchsorted(bps, lo, side="right") > 0
    trip = np.stack([look.masks_at(lo), look.masks_at(hi), look.masks_at((lo + hi) / 2)], axis=1)
    for jj in np.flatnonzero(inside):
        out[jj + 1] = row_of(frozenset(look.masks_in(float(lo[jj]), float(hi[jj]))))
    plain = np.flatnonzero(~inside)
    uniq, inv = np.unique(trip[plain], axis=0, return_inverse=True)
    for u, masks in enumerate(uniq):
        out[plain[inv.reshape(-1) == u] + 1] = row_of(frozenset(int(m) for m in masks))
    return out


#: the most (model state, token) pairs a problem keeps advanced (then the cache starts again)
_ADVANCE_CACHE_MAX = 200_000

class _BoundGraph:
    """The abstract graph of the bound's DP: contexts (``ctx``: last ``context`` pose ids -> index;
    ``last``: the pose each ends in) and edges grouped by source context (those of context i are
    ``start[i]:start[i + 1]``: ``tgt`` target, ``cost``), a target being a (destination context,
    translation) pair (``tgt_dst``; ``tgt_tu`` an index into the distinct translations ``t_u``):
    the DP takes the landing minimum once per target and row. Read-only once built (shared by
    every bound of one model)."""

    __slots__ = ("ctx", "last", "start", "tgt", "cost", "t_u", "tgt_dst", "tgt_tu", "n_edges")

    def __init__(self, keys: np.ndarray, t: np.ndarray, cost: np.ndarray, start_ctx: tuple[int, ...]) -> None:
        """keys: (E, context + 1) the edges' contexts and next pose, in the order that numbers the
        contexts (by first appearance over source, destination, source, ...; ``start_ctx`` last);
        t, cost: (E,) their translations and costs."""
        E, width = keys.shape
        seq = np.empty((2 * E + 1, width - 1), dtype=np.int64)
        seq[0:2 * E:2], seq[1:2 * E:2], seq[2 * E] = keys[:, :-1], keys[:, 1:], start_ctx
        # the distinct contexts and their first appearance: each row packed into one int64 (pose
        # ids >= -1, base max + 2) where it fits, a 1-D unique being much cheaper than axis=0's
        base = int(seq.max(initial=0)) + 2
        if base ** (width - 1) < 2 ** 62:
            packed = np.zeros(len(seq), dtype=np.int64)
            for col in range(width - 1):
                packed = packed * base + (seq[:, col] + 1)
            _, first, inv = np.unique(packed, return_index=True, return_inverse=True)
        else:
            _, first, inv = np.unique(seq, axis=0, return_index=True, return_inverse=True)
        rank = np.argsort(first)  # the contexts in order of first appearance
        ids = np.empty(len(first), dtype=np.int64)
        ids[rank] = np.arange(len(first))
        ids = ids[inv.reshape(-1)]
        ordered = seq[first[rank]]
        self.ctx = {tuple(row): i for i, row in enumerate(ordered.tolist())}
        self.last = np.ascontiguousarray(ordered[:, -1])
        src, dst = ids[0:2 * E:2], ids[1:2 * E:2]
        order = np.argsort(src, kind="stable")
        self.n_edges = E
        self.start = np.searchsorted(src[order], np.arange(len(first) + 1)).astype(np.int64)
        self.cost = np.ascontiguousarray(cost[order], dtype=float)
        t_u, t_inv = np.unique(t, return_inverse=True)
        self.t_u = t_u if t_u.size else np.zeros(1)
        tgt, tinv = np.unique(dst * len(self.t_u) + t_inv.reshape(-1), return_inverse=True)
        self.tgt = tinv.reshape(-1).astype(np.int64)[order]
        self.tgt_dst, self.tgt_tu = tgt // len(self.t_u), tgt % len(self.t_u)


def _bound_graph(problem: Problem, lm_costs: Mapping | None, context: int) -> _BoundGraph:
    """The bound's graph for ``problem`` (shared by the problems of one model, :func:`csearch.shared`).
    Edges: every known transition (penalty-only, context 1) or every (context, next pose) of
    ``lm_costs`` sorted; contexts are numbered in order of first appearance over the edges, the
    start context last if no edge has it. Shared only for the penalty-only bound and for an
    ``lm_costs`` that is itself shared (not a re-plan's seeded enumeration, nor a caller's dict,
    which could change)."""
    def make() -> _BoundGraph:
        tok_off, succ_b, succ_t = problem.successor_arrays()
        succ_a = np.repeat(np.arange(len(tok_off) - 1, dtype=np.int64), np.diff(tok_off))
        if lm_costs is None:
            keys, t = np.column_stack([succ_a, succ_b]), succ_t
            cost = np.zeros(len(t))
        else:
            if isinstance(lm_costs, csearch.LMCosts):  # the enumeration's own arrays, already sorted
                keys, cost = lm_costs.table_keys, lm_costs.table_costs
                if keys.shape[1] != context + 1:
                    raise ValueError(f"model costs of {keys.shape[1] - 1} poses of context for a bound of {context}")
            else:
                keys = np.array([key + (b,) for key, b in lm_costs], dtype=np.int64).reshape(-1, context + 1)
                cost = np.fromiter(lm_costs.values(), dtype=float, count=len(lm_costs))
                order = np.lexsort(keys.T[::-1]) if len(keys) else np.zeros(0, np.int64)  # sorted(lm_costs)
                keys, cost = keys[order], cost[order]
            # each edge's translation: its (last pose, b) transition's, looked up among the
            # transitions (a * V + b increases along them)
            V = len(problem.vocab)
            pairs = succ_a * V + succ_b
            want = keys[:, -2] * V + keys[:, -1]
            at = np.minimum(np.searchsorted(pairs, want), max(len(pairs) - 1, 0))
            if len(want) and (not len(pairs) or (pairs[at] != want).any()):
                raise ValueError("the bound's model costs name a transition the problem does not have")
            t = succ_t[at] if len(want) else np.zeros(0)
        keys = keys.reshape(-1, context + 1)
        return _BoundGraph(keys, t.reshape(-1), cost, (-1,) * (context - 1) + (problem.start_id,))

    if lm_costs is not None and not csearch.is_shared(lm_costs):
        return make()  # a re-plan's seeded enumeration, or a caller's own dict: not shared
    return csearch.shared((problem.scorer, problem.translation), (problem.translation.translations_, lm_costs),
                          ("graph", context, problem.start_id, problem.scale, problem.usable.tobytes()), make)


def clear_shared_bounds() -> None:
    """Forget the state enumerations, model graphs and bound graphs shared by the Problems of one
    model (:func:`motionlm.planning.csearch.shared`): the next bound of every model is built from
    scratch, what a fresh process pays."""
    csearch.clear_shared()


class Heuristic:
    """An admissible lower bound h(previous pose, pose, position) on the cost still to pay.

    Dynamic programming over (context, cell of remaining distance), cells ``cell_m`` wide. A context
    is the pair (previous pose, pose) when the model's states can be enumerated (the bound then
    uses the model's smallest -log10 P(b | .. p a) over every reachable state ending in p a), else
    the pose alone with transition cost 0 (penalty-only). The cost to go from a context with
    remaining distance r is at least that optimistic transition cost plus the smallest penalty b
    can have anywhere the step may land, plus the bound from the next context. Translations are
    rounded in the planner's favour (up to whole cells), hold limits are ignored: every real
    continuation maps to a path of this relaxation with no larger cost, so h never overestimates,
    and h = inf proves the end cannot be reached. The slip limit (``Task.max_slip_m``) is ignored
    too: it only removes paths, so the bound stays admissible for a task that sets it.

    The bound holds for the problem it was built for: :meth:`fits` tells whether another problem
    poses the same one (equal task, the same scorer and translation model).
    """

    def __init__(self, problem: Problem, lm_costs: Mapping[tuple[tuple[int, ...], int], float] | None, *,
                 cell_m: float = DEFAULT_CELL_M, context: int = _ASTAR.context, from_m: float = 0.0,
                 previous: "Heuristic | None" = None) -> None:
        """from_m: the bound is needed only at positions >= from_m (a re-plan's): the rows of
        larger remaining distance are left at 0 (admissible, uninformed). previous: the bound of
        a problem of the same walk that differs only in its windows (a scene change): its model
        bound is reused and so are its rows wherever the two tasks agree from there to the end."""
        if not (isinstance(cell_m, (int, float)) and cell_m > 0):
            raise ConfigError(f"planner.cell_m must be > 0, got {cell_m!r}")
        self._built_for = (problem.task, problem.scorer, problem.translation)
        self.kind = "lm+penalty" if lm_costs is not None else "penalty"
        self.cell_m = float(cell_m)
        self.lm_costs = lm_costs
        D, V = problem.distance_m, len(problem.vocab)
        K = int(math.floor(D / cell_m)) + 1  # cells 0..K-1 cover remaining distance (0, D]
        self.K = K
        self.from_m = float(from_m)
        # abstract nodes: contexts; edges: context -> next context with (translation, optimistic cost)
        self.context = context if lm_costs is not None else 1
        graph = _bound_graph(problem, lm_costs, self.context)
        self._ctx = graph.ctx
        last, N = graph.last, len(graph.last)
        # penalty table: allowed mask -> (V,) penalty of each pose (inf where it uses a forbidden limb)
        pen_of_mask = np.full((16, V), INF)
        unused_all = np.array([[_POPCOUNT[m & ~int(x) & 15] for x in problem.mask] for m in range(16)])
        for m in range(16):
            ok = ((problem.mask & ~m) == 0) & problem.usable
            pen_of_mask[m, ok] = problem.weight * unused_all[m, ok]
        # MP[j + 1]: min penalty over the positions of cell j; MP[0]: the done cell (position >= D)
        MPt = _min_penalty_rows(problem, pen_of_mask, K, cell_m)
        self._MPt = MPt
        self._signature = (problem.scorer, problem.translation, problem.end_id, problem.distance_m, self.cell_m,
                           self.context, tuple(problem.usable), problem.weight, id(lm_costs))
        # the last row a path at from_m can query (+1: rounding)
        last_row = K if from_m <= 0 else min(K, int(max(D - from_m, 0.0) // cell_m) + 2)
        first = 0
        if previous is not None and previous._signature == self._signature:
            same = np.all(previous._MPt == MPt, axis=1)
            first = int(np.argmin(same)) if not same.all() else K + 1
            first = min(first, int(previous._last_row) + 1)
        self._last_row = last_row
        if first > 0:
            H = previous.H.copy()
        else:
            H = np.empty((K + 1, N))
        if first <= last_row:
            H[first:last_row + 1] = INF
            if first == 0:
                H[0, last == problem.end_id] = 0.0  # done cell: the end pose ends the plan
        H[last_row + 1:] = 0.0  # never queried from positions >= from_m: the trivial bound
        if first <= last_row and graph.n_edges:
            _cbound.dp_rows(H, MPt, last, graph.t_u, graph.tgt_dst, graph.tgt_tu, graph.start, graph.tgt, graph.cost,
                            self.cell_m, POSITION_TOL_M, first, last_row)
        self.rows_computed = max(0, last_row + 1 - first)
        self.H = H
        self.D = D

    def __call__(self, last: tuple[int, ...], position_m: float) -> float:
        """h for a path whose last poses are ``last`` (at least ``context`` of them, -1 = <s>),
        standing at ``position_m``."""
        i = self._ctx.get(tuple(last[-self.context:]))
        if i is None:
            return INF  # a context no reachable model state has: the path cannot occur
        r = self.D - position_m
        if r <= POSITION_TOL_M:
            return self.H.item(0, i)
        j = min(int(r // self.cell_m), self.K - 1)
        return self.H.item(j + 1, i)

    def fits(self, problem: Problem) -> bool:
        """Whether this bound is the one of ``problem``: its task equal to the one the bound was
        built for, its scorer and translation model the same objects."""
        task, scorer, translation = self._built_for
        return problem.scorer is scorer and problem.translation is translation and problem.task == task


def build_heuristic(problem: Problem, kind: str = _ASTAR.heuristic, *, max_states: int = _ASTAR.max_heuristic_states,
                    cell_m: float = DEFAULT_CELL_M, context: int = _ASTAR.context, from_m: float = 0.0,
                    seeds: Sequence[tuple[Hashable, tuple[int, ...]]] = (), previous: Heuristic | None = None
                    ) -> Heuristic | None:
    """kind: 'auto' (the model bound when its states can be enumerated, else penalty-only),
    'lm' (the model bound, ConfigError if it cannot be enumerated), 'penalty', or 'none'.

    Kept in ``problem.heuristics``: built once per problem and parameters, however often the
    problem is searched. Pass the result to ``astar(..., heuristic=h)`` or ``beam`` to reuse it
    for another Problem of the same task, scorer and translation model.

    For re-planning (:mod:`motionlm.planning.replan`): ``from_m`` builds only the rows needed at
    positions >= from_m; ``seeds`` adds (model state, last ``context`` pose ids) pairs the state
    enumeration starts from besides ``<s> start``; ``previous``, the bound of the scene before a
    change (same walk, scorer, translation model, limbs and end pose, other windows), lends its
    model bound and the rows where the two tasks agree."""
    if kind not in ("auto", "lm", "penalty", "none"):
        raise ConfigError(f"planner.heuristic must be auto, lm, penalty or none, got {kind!r}")
    if kind == "none":
        return None
    if not isinstance(context, int) or not 1 <= context <= MAX_CONTEXT:
        raise ConfigError(f"planner.context must be an int in 1..{MAX_CONTEXT}, got {context!r}")
    seeds = tuple(seeds)
    key = (kind, max_states, cell_m, context) + ((float(from_m), seeds) if from_m or seeds else ())
    h = problem.heuristics.get(key)
    if h is not None:
        return h
    lm_costs = None
    if kind in ("auto", "lm"):
        if previous is not None and previous.lm_costs is not None and previous.context == context and \
                previous._lm_key == _lm_key(problem, max_states, context, seeds):
            lm_costs = previous.lm_costs
        elif seeds:  # a re-plan's own enumeration (from its current state): nothing to share
            lm_costs = optimistic_lm_costs(problem, max_states=max_states, context=context, seeds=seeds)
        else:
            lm_costs = csearch.shared((problem.scorer, problem.translation), (problem.translation.translations_,),
                                      ("lm_costs",) + _lm_key(problem, max_states, context, seeds)[2:],
                                      lambda: optimistic_lm_costs(problem, max_states=max_states, context=context,
                                                                  seeds=seeds))
        if lm_costs is None and kind == "lm":
            raise ConfigError(f"planner.heuristic=lm: the model has more than {max_states} reachable states "
                              "(a neural model?); use heuristic=auto or penalty")
    h = Heuristic(problem, lm_costs, cell_m=cell_m, context=context, from_m=from_m, previous=previous)
    h._lm_key = _lm_key(problem, max_states, context, seeds)
    problem.heuristics[key] = h
    return h


def _lm_key(problem: Problem, max_states: int, context: int, seeds: tuple) -> tuple:
    """What the state enumeration of :func:`optimistic_lm_costs` depends on."""
    return (problem.scorer, problem.translation, problem.start_id, tuple(problem.usable), max_states, context, seeds)


# ---------------------------------------------------------------------------------------------
# paths


def _start_last(problem: Problem) -> tuple[int, ...]:
    return (-1,) * (MAX_CONTEXT - 1) + (problem.start_id,)


class _Node:
    """One search path, by its last step (``parent`` links back to the start).

    cost: -log10 P(W) + penalty(W) of the path so far (>= 0, no unit); pos_m: the CoM position
    along the walk (m); token_id: the last pose's vocabulary id; lm_state: the model state after it;
    hold_start_m: per limb (LIMB_ORDER) the position where its current contact began (m), -1 when
    the limb is free; log10_prob, penalty, translation_m, estimated: this last step's
    log10 P(pose | context), unused-contact penalty, CoM translation (m) and whether the
    translation was geometrically estimated; last_ids: the last MAX_CONTEXT pose ids (-1 = <s>),
    the heuristic's context; slip: None when the task has no slip limit, else per limb the
    (min, max) world x (m) of its current contact over the poses of its hold, None when free.
    """

    __slots__ = ("cost", "pos_m", "token_id", "lm_state", "hold_start_m", "parent", "log10_prob", "penalty",
                 "translation_m", "estimated", "last_ids", "slip")

    def __init__(self, cost, pos_m, token_id, lm_state, hold_start_m, parent, log10_prob, penalty, translation_m,
                 estimated, slip=None):
        self.cost, self.pos_m, self.token_id, self.lm_state = cost, pos_m, token_id, lm_state
        self.hold_start_m, self.parent, self.log10_prob, self.penalty = hold_start_m, parent, log10_prob, penalty
        self.translation_m, self.estimated, self.slip = translation_m, estimated, slip
        self.last_ids = (parent.last_ids[1:] + (token_id,)) if parent is not None else None

    def key(self) -> tuple:
        if self.slip is None:
            return (self.lm_state, self.token_id, round(self.pos_m, 9), self.hold_start_m)
        return (self.lm_state, self.token_id, round(self.pos_m, 9), self.hold_start_m, _round_slip(self.slip))

    def learn_key(self) -> tuple:
        """key() with the hold starts rounded too: a re-plan's state, rebuilt from the hold used
        (position - hold start), meets the state an earlier search expanded."""
        k = (self.lm_state, self.token_id, round(self.pos_m, 9), tuple(round(h, 9) for h in self.hold_start_m))
        return k if self.slip is None else k + (_round_slip(self.slip),)


def _round_slip(slip: tuple) -> tuple:
    return tuple(None if iv is None else (round(iv[0], 9), round(iv[1], 9)) for iv in slip)


class _Search:
    """Shared machinery: the start path, expansion under constraints 2-3, goal test, plans."""

    def __init__(self, problem: Problem, strategy: str, *, max_iterations: int, time_limit_s: float,
                 heuristic: Heuristic | None, rows_cache: dict | None = None) -> None:
        if not isinstance(max_iterations, int) or max_iterations < 1:
            raise ConfigError(f"planner.max_iterations must be an int >= 1, got {max_iterations!r}")
        if not (isinstance(time_limit_s, (int, float)) and time_limit_s > 0):
            raise ConfigError(f"planner.time_limit_s must be > 0, got {time_limit_s!r}")
        self.p, self.strategy = problem, strategy
        self.max_iterations, self.time_limit_s = max_iterations, float(time_limit_s)
        self.h = heuristic
        self.t0 = time.perf_counter()
        self.iterations = self.expansions = self.lm_calls = self.pruned = 0
        self.heuristic_time_s = 0.0
        self.cost_lower_bound: float | None = None  # set by the strategies that certify one
        self.slip_rejected = 0  # successors refused by the slip limit (Task.max_slip_m)
        self._rows: dict[Hashable, np.ndarray] = {} if rows_cache is None else rows_cache

    # -- model rows, cached per state
    def rows(self, states: Sequence[Hashable]) -> list[np.ndarray]:
        missing = [s for s in dict.fromkeys(states) if s not in self._rows]
        if missing:
            out = self.p.scorer.logprobs(missing)
            self.lm_calls += 1
            for s, row in zip(missing, out):
                self._rows[s] = np.asarray(row, dtype=np.float64).tolist()  # Python floats: fast to index
        return [self._rows[s] for s in states]

    def start(self) -> _Node:
        p = self.p
        s_init = p.scorer.initial_state()
        lp = float(self.rows([s_init])[0][p.start_id])
        if lp == -INF:
            raise NoPlanFound(f"the model gives the start pose {p.task.start_token} probability 0 after <s>",
                              reason="end_unreachable")
        m = int(p.mask[p.start_id])
        allowed = p.allowed(0.0)
        pen = p.weight * _POPCOUNT[allowed & ~m & 15]
        holds = tuple(0.0 if m & (1 << i) else _NO_HOLD for i in range(4))
        slip = None
        if p.max_slip is not None:
            slip = tuple((x, x) if m & (1 << i) else None
                         for i, x in ((i, p.contact_x_m(p.start_id, 0.0, i)) for i in range(4)))
        node = _Node(-lp + pen, 0.0, p.start_id, p.scorer.advance(s_init, p.start_id), holds, None, lp, pen, 0.0,
                     False, slip)
        node.last_ids = _start_last(p)
        return node

    def children(self, node: _Node, row: list[float]) -> list[_Node]:
        """Every successor allowed where it lands (constraint 2) within its hold limits (constraint 3)
        and, with ``Task.max_slip_m``, its slip limit; ``row``: log10 P(. | node's model state) per
        token id."""
        p = self.p
        out = []
        pos0, hold0, cost0 = node.pos_m, node.hold_start_m, node.cost
        allowed_at, max_hold, weight = p.allowed, p.max_hold, p.weight
        max_slip, slip0 = p.max_slip, node.slip
        for b, t, est, m_b, keep, begin in p._expand[node.token_id]:
            lp = row[b]
            if lp == -INF:
                continue
            pos = pos0 + t
            allowed = allowed_at(pos)
            if m_b & ~allowed:
                continue  # constraint 2
            ok = True
            for i in keep:
                if pos - hold0[i] > max_hold[i] + POSITION_TOL_M:
                    ok = False  # constraint 3
                    break
            if not ok:
                continue
            slip = None
            if max_slip is not None:
                slip = _extend_slip(slip0, p.contact_x[b], pos, m_b, max_slip)
                if slip is None:
                    self.slip_rejected += 1
                    continue
            holds = tuple(hold0[i] if i in keep else pos if begin >> i & 1 else _NO_HOLD for i in range(4))
            pen = weight * _POPCOUNT[allowed & ~m_b & 15]
            out.append(_Node(cost0 - lp + pen, pos, b, None, holds, node, lp, pen, t, est, slip))
        # advance the model state only for the children kept (cached per problem: n-gram states recur)
        cache, state = p.advance_cache, node.lm_state
        if len(cache) > _ADVANCE_CACHE_MAX:
            cache.clear()
        for ch in out:
            k = (state, ch.token_id)
            nxt = cache.get(k)
            if nxt is None:
                nxt = cache[k] = p.scorer.advance(state, ch.token_id)
            ch.lm_state = nxt
        self.expansions += len(out)
        return out

    def is_goal(self, node: _Node) -> bool:
        return node.token_id == self.p.end_id and node.pos_m >= self.p.distance_m - POSITION_TOL_M

    def out_of_budget(self) -> str | None:
        if self.iterations >= self.max_iterations:
            return f"the iteration budget of {self.max_iterations} is spent"
        if time.perf_counter() - self.t0 > self.time_limit_s:
            return f"the time budget of {self.time_limit_s:g} s is spent"
        return None

    def stats(self) -> SearchStats:
        return SearchStats(strategy=self.strategy, iterations=self.iterations, expansions=self.expansions,
                           lm_calls=self.lm_calls, time_s=time.perf_counter() - self.t0,
                           heuristic=self.h.kind if self.h is not None else "none", pruned=self.pruned,
                           heuristic_time_s=self.heuristic_time_s, cost_lower_bound=self.cost_lower_bound)

    def plan(self, node: _Node | None, *, complete: bool = True) -> Plan | None:
        if node is None:
            return None
        chain = []
        while node is not None:
            chain.append(node)
            node = node.parent
        chain.reverse()
        vocab = self.p.vocab
        steps = tuple(PlanStep(index=i, origin=vocab.token(a.token_id), destination=vocab.token(b.token_id),
                               translation_m=b.translation_m, distance_m=b.pos_m, log10_prob=b.log10_prob,
                               penalty=b.penalty, estimated=b.estimated)
                      for i, (a, b) in enumerate(zip(chain, chain[1:]), start=1))
        return Plan(tokens=tuple(vocab.token(n.token_id) for n in chain), steps=steps,
                    start_log10_prob=chain[0].log10_prob, start_penalty=chain[0].penalty, stats=self.stats(),
                    task_name=self.p.task.name, translation_scale=self.p.scale, complete=complete,
                    start_m=chain[0].pos_m)

    def fail(self, reason: str, why: str, best: _Node | None) -> NoPlanFound:
        task = self.p.task
        return NoPlanFound(f"{self.strategy}: no plan for task {task.name or '(unnamed)'} "
                           f"({task.distance_m} m, {task.start_token} -> {task.end_token}): {why}",
                           reason=reason, best_partial=self.plan(best, complete=False))

    def exhausted(self, best: _Node | None, *, sound: bool) -> NoPlanFound:
        if sound and self.slip_rejected:
            return self.fail("slip_limit", "every path breaks a hold limit (constraint 3) or the slip limit before "
                             f"reaching the end ({self.slip_rejected} successors refused because a held limb's poses "
                             f"would put its contact more than max_slip_m={self.p.max_slip} m apart); "
                             f"max_hold_m={dict(self.p.task.max_hold_m)}; loosen max_slip_m or the holds", best)
        if sound:
            return self.fail("hold_limit", "every path breaks a hold limit (constraint 3) before reaching the end; "
                             f"max_hold_m={dict(self.p.task.max_hold_m)}", best)
        return self.fail("budget", f"the search space is exhausted after dropping {self.pruned} paths "
                         "(pruning or beam width); widen the beam or loosen the pruning", best)


def _extend_slip(slip0: tuple | None, offsets: tuple[float, ...], pos: float, mask: int, max_slip: float
                 ) -> tuple | None:
    """The per-limb (min, max) contact x after a pose of contact ``mask`` and forward contact
    ``offsets`` at ``pos`` follows a path whose intervals are ``slip0`` (None for a free limb: the
    contact begins here); None when a held limb's interval gets wider than ``max_slip``."""
    out = []
    for i in range(4):
        if not mask >> i & 1:
            out.append(None)
            continue
        x = pos + offsets[i]
        iv = slip0[i] if slip0 is not None else None
        if iv is None:
            out.append((x, x))
            continue
        lo, hi = min(iv[0], x), max(iv[1], x)
        if hi - lo > max_slip + POSITION_TOL_M:
            return None
        out.append((lo, hi))
    return tuple(out)


def diagnose(problem: Problem, heuristic: Heuristic | None) -> None:
    """Raise NoPlanFound when the task is provably infeasible before any search."""
    if problem.end_id not in problem.reachable_tokens():
        raise NoPlanFound(f"end pose {problem.task.end_token} is unreachable from {problem.task.start_token}: "
                          "no chain of known transitions (with the limbs this task allows) leads there",
                          reason="end_unreachable")
    h = heuristic if heuristic is not None else build_heuristic(problem, "penalty")
    if h(_start_last(problem), 0.0) == INF:
        raise NoPlanFound(f"the distance of {problem.task.distance_m} m cannot be covered: no chain of known "
                          f"transitions from {problem.task.start_token} reaches it and ends in "
                          f"{problem.task.end_token} with every pose allowed where it stands (constraint 2)",
                          reason="distance_unreachable")


# ---------------------------------------------------------------------------------------------
# the strategies


def best_first(problem: Problem, *, prune_period: int = _BEST_FIRST.prune_period,
               prune_thresh_m: float = _BEST_FIRST.prune_thresh_m, max_iterations: int = _BEST_FIRST.max_iterations,
               time_limit_s: float = _BEST_FIRST.time_limit_s, merge_states: bool = _BEST_FIRST.merge_states) -> Plan:
    """Algorithm 1 (see the module docstring). ``prune_period=0``: no pruning (exhaustive, exact).

    ``merge_states=True`` (not in the paper) keeps only the cheapest of the paths that reach the
    same search state (equal futures), which leaves the result exact and makes the exhaustive
    search tractable on large models.
    """
    if not isinstance(prune_period, int) or prune_period < 0:
        raise ConfigError(f"planner.prune_period must be an int >= 0 (0 = no pruning), got {prune_period!r}")
    if not (isinstance(prune_thresh_m, (int, float)) and prune_thresh_m >= 0):
        raise ConfigError(f"planner.prune_thresh_m must be >= 0, got {prune_thresh_m!r}")
    diagnose(problem, None)
    name = "best_first" if prune_period else "best_first(exhaustive)"
    s = _Search(problem, name + ("+merge" if merge_states else ""),
                max_iterations=max_iterations, time_limit_s=time_limit_s, heuristic=None)
    counter = 0
    start = s.start()
    heap = [(start.cost, counter, start)]
    seen: dict[tuple, float] = {start.key(): start.cost}
    best = None
    i = 1
    while True:
        if not heap:
            raise s.exhausted(best, sound=s.pruned == 0)
        why = s.out_of_budget()
        if why:
            raise s.fail("budget", why, best)
        _, _, best = heapq.heappop(heap)  # line 5
        if merge_states and best.cost > seen.get(best.key(), INF):
            continue  # a cheaper path to the same state was taken
        s.iterations = i
        if prune_period and i % prune_period == 0:  # lines 6-15
            prune_dist = best.pos_m - prune_thresh_m
            kept = [e for e in heap if e[2].pos_m >= prune_dist]
            s.pruned += len(heap) - len(kept)
            heap = kept
            heapq.heapify(heap)
        if s.is_goal(best):  # lines 16-17
            return s.plan(best)
        row = s.rows([best.lm_state])[0]
        for ch in s.children(best, row):  # lines 19-23
            if merge_states:
                k = ch.key()
                if ch.cost >= seen.get(k, INF):
                    continue
                seen[k] = ch.cost
            counter += 1
            heapq.heappush(heap, (ch.cost, counter, ch))
        i += 1


def _informed_search(problem: Problem, strategy: str, *, heuristic: str | Heuristic, max_iterations: int,
                     time_limit_s: float, max_heuristic_states: int, cell_m: float, context: int
                     ) -> tuple[_Search, Callable]:
    """The heuristic built (its time recorded) or the one given checked, the task diagnosed, the
    search set up: what A* and the beam share. Returns the search and h (0 everywhere with
    heuristic='none')."""
    t0 = time.perf_counter()
    if isinstance(heuristic, Heuristic):
        if not heuristic.fits(problem):
            raise ConfigError(f"{strategy}: the heuristic given was built for another problem (another task, "
                              "scorer or translation model); build it with build_heuristic(problem)")
        h: Heuristic | None = heuristic
    else:
        h = build_heuristic(problem, heuristic, max_states=max_heuristic_states, cell_m=cell_m, context=context)
    diagnose(problem, h)
    s = _Search(problem, strategy, max_iterations=max_iterations, time_limit_s=time_limit_s, heuristic=h)
    s.heuristic_time_s = s.t0 - t0
    return s, (h if h is not None else (lambda last, pos: 0.0))


def astar(problem: Problem, *, heuristic: str | Heuristic = _ASTAR.heuristic, max_iterations: int = _ASTAR.max_iterations,
          time_limit_s: float = _ASTAR.time_limit_s, max_heuristic_states: int = _ASTAR.max_heuristic_states,
          cell_m: float = _ASTAR.cell_m, context: int = _ASTAR.context) -> Plan:
    """Exact A*: f = cost + h with an admissible h, duplicate states merged, no pruning.

    heuristic: a kind for :func:`build_heuristic` (with ``max_heuristic_states``, ``cell_m``,
    ``context``), or a :class:`Heuristic` built for this problem (those three are then unused).

    With a model bound (an n-gram scorer) the search loop runs in C over the model's enumerated
    state graph (:mod:`motionlm.planning.csearch`): the same plan, iterations and stats; the
    Python loop below runs where it does not apply (penalty-only or no heuristic, a neural scorer)."""
    s, hf = _informed_search(problem, "astar", heuristic=heuristic, max_iterations=max_iterations,
                             time_limit_s=time_limit_s, max_heuristic_states=max_heuristic_states, cell_m=cell_m,
                             context=context)
    node = _astar_compiled(s, hf)  # the loop in C where it applies (None: it does not)
    return s.plan(node if node is not None else _astar_run(s, hf, s.start()))


def _astar_compiled(s: "_Search", hf: Callable) -> "_Node | None":
    """``_astar_run(s, hf, s.start())`` with its loop in C (:mod:`motionlm.planning.csearch`): the
    same goal node, counts and NoPlanFound. None, with ``s`` untouched, where it does not apply:
    hf not a Heuristic with a model bound (penalty-only, none, a neural scorer), the model graph
    over its node limit, the scorer's initial state met again after a pose, or csearch.applies
    false (turned off, a walk over 100 km)."""
    p = s.p
    if not (isinstance(hf, Heuristic) and hf.lm_costs is not None and csearch.applies(p)):
        return None
    graph = csearch.model_graph(p, context=hf.context)
    if graph is None or p.scorer.initial_state() in graph.state_index:
        return None  # (the start's row would be counted once with the expanded states')
    start = s.start()
    status, (iterations, expansions, slip_rejected, states), steps = csearch.run(
        p, graph, hf, start, max_iterations=s.max_iterations, time_left_s=s.time_limit_s - (time.perf_counter() - s.t0))
    s.iterations += iterations
    s.expansions += expansions
    s.slip_rejected += slip_rejected
    s.lm_calls += states  # one row per distinct state expanded, as rows() counts them
    node = None if steps is None else start
    # the path's nodes carry no hold starts or slip (only the Plan is built from them)
    for token_id, lm_state, translation_m, estimated, cost, pos_m, lp, pen in steps or ():
        node = _Node(cost, pos_m, token_id, lm_state, None, node, lp, pen, translation_m, estimated)
    if status == 0:
        s.cost_lower_bound = node.cost  # f is admissible and popped in order: this cost is the optimum
        return node
    if status == 1:
        raise s.exhausted(node, sound=True)
    if status == 4:
        raise s.fail("budget", f"the memory budget of {csearch.MAX_SEARCH_NODES} stored paths is spent "
                     "(motionlm.planning.csearch.MAX_SEARCH_NODES)", node)
    raise s.fail("budget", s.out_of_budget() or f"the time budget of {s.time_limit_s:g} s is spent", node)


def _astar_run(s: "_Search", hf: Callable, start: "_Node", learned: dict | None = None) -> "_Node":
    """A* from ``start``: the goal node of least cost (s.cost_lower_bound set to its cost).

    learned (re-planning): search state (:meth:`_Node.learn_key`) -> a lower bound on its cost to
    go learned by earlier searches of the same problem (Adaptive A*), used as max(h, learned); on
    success it is updated with optimum - cost for every state this search expanded."""
    counter = 0
    h0 = hf(start.last_ids, start.pos_m)
    if learned:
        h0 = max(h0, learned.get(start.learn_key(), 0.0))
    # ties in f go to the path further along (then insertion order): fewer iterations, same optimum
    heap = [(start.cost + h0, -start.pos_m, counter, start)]
    best_cost = {start.key(): start.cost}
    expanded = []
    best = None
    while True:
        if not heap:
            raise s.exhausted(best, sound=True)
        why = s.out_of_budget()
        if why:
            raise s.fail("budget", why, best)
        node = heapq.heappop(heap)[-1]
        if node.cost > best_cost.get(node.key(), INF):
            continue  # a better path to the same state was expanded
        best = node
        s.iterations += 1
        if s.is_goal(node):
            s.cost_lower_bound = node.cost  # f is admissible and popped in order: this cost is the optimum
            if learned is not None:
                for n in expanded:
                    k = n.learn_key()
                    v = node.cost - n.cost
                    if v > learned.get(k, 0.0):
                        learned[k] = v
            return node
        if learned is not None:
            expanded.append(node)
        row = s.rows([node.lm_state])[0]
        for ch in s.children(node, row):
            hv = hf(ch.last_ids, ch.pos_m)
            if hv == INF:
                continue
            if learned:
                hv = max(hv, learned.get(ch.learn_key(), 0.0))
            k = ch.key()
            if ch.cost >= best_cost.get(k, INF):
                continue
            best_cost[k] = ch.cost
            counter += 1
            heapq.heappush(heap, (ch.cost + hv, -ch.pos_m, counter, ch))


def beam(problem: Problem, *, width: int = _BEAM.width, heuristic: str | Heuristic = _BEAM.heuristic,
         max_iterations: int = _BEAM.max_iterations, time_limit_s: float = _BEAM.time_limit_s,
         max_heuristic_states: int = _BEAM.max_heuristic_states, cell_m: float = _BEAM.cell_m,
         context: int = _BEAM.context) -> Plan:
    """Width-``width`` beam: per step one batched ``logprobs`` over the frontier, keep the best by f.

    Stops when no frontier path can beat the best complete plan (f >= its cost) or the frontier
    is empty. Not exact: the beam may drop the optimum. heuristic: as for :func:`astar`.

    The plan certifies how far it can be from the optimum (``plan.certified_gap``): the optimal
    path either survives in the beam (the beam then finds a plan at least as good) or one of its
    prefixes was dropped, whose f = cost + h is <= the optimum (h admissible). So the optimum is
    >= min(the beam's cost, the least f of every path dropped by the width or left at a budget
    stop), and >= f(start); ``stats.cost_lower_bound`` is the larger of the two. A gap of 0 proves
    the plan optimal.
    """
    if not isinstance(width, int) or width < 1:
        raise ConfigError(f"planner.width must be an int >= 1, got {width!r}")
    s, hf = _informed_search(problem, "beam", heuristic=heuristic, max_iterations=max_iterations,
                             time_limit_s=time_limit_s, max_heuristic_states=max_heuristic_states, cell_m=cell_m,
                             context=context)
    return _beam_run(s, hf, s.start(), width)


def _beam_run(s: "_Search", hf: Callable, start: "_Node", width: int) -> Plan:
    """The beam of :func:`beam` from ``start``."""
    frontier = [start]
    start_f = frontier[0].cost + hf(frontier[0].last_ids, frontier[0].pos_m)
    dropped_f = INF  # the least f of the paths dropped by the width
    done: _Node | None = None
    best = frontier[0]

    def finish(left: list[_Node]) -> Plan:
        least = min([dropped_f, done.cost] + [n.cost + hf(n.last_ids, n.pos_m) for n in left])
        s.cost_lower_bound = min(done.cost, max(start_f, least))
        return s.plan(done)

    while True:
        if not frontier:
            if done is not None:
                return finish([])
            raise s.exhausted(best, sound=False)
        why = s.out_of_budget()
        if why:
            if done is not None:
                return finish(frontier)
            raise s.fail("budget", why, best)
        s.iterations += 1
        rows = s.rows([n.lm_state for n in frontier])  # one batched call for the whole frontier
        cands: dict[tuple, tuple[float, int, _Node]] = {}
        order = 0
        for n, row in zip(frontier, rows):
            for ch in s.children(n, row):
                if s.is_goal(ch) and (done is None or ch.cost < done.cost):
                    done = ch
                f = ch.cost + hf(ch.last_ids, ch.pos_m)
                if f == INF:
                    continue
                k = ch.key()
                if k not in cands or f < cands[k][0]:
                    order += 1
                    cands[k] = (f, order, ch)
        ranked = sorted(cands.values(), key=lambda e: (e[0], e[1]))
        s.pruned += max(0, len(ranked) - width)
        if len(ranked) > width:
            dropped_f = min(dropped_f, ranked[width][0])
        if done is not None:
            ranked = [e for e in ranked if e[0] < done.cost]
        frontier = [e[2] for e in ranked[:width]]
        if frontier:
            best = frontier[0]


STRATEGIES = {"best_first": best_first, "astar": astar, "beam": beam}


def plan(task: Task, scorer: Scorer, translation: TranslationModel, *, strategy: str = "astar",
         representatives: Mapping[str, object] | None = None, skeletons: Mapping[str, object] | None = None,
         **options) -> Plan:
    """Plan ``task`` with ``strategy`` ('best_first' | 'astar' | 'beam') and its options;
    ``representatives`` / ``skeletons`` as :class:`Problem` takes them (needed for ``max_slip_m``)."""
    if strategy not in STRATEGIES:
        raise ConfigError(f"planner.strategy must be one of {sorted(STRATEGIES)}, got {strategy!r}")
    problem = Problem(task, scorer, translation, representatives=representatives, skeletons=skeletons)
    return STRATEGIES[strategy](problem, **options)
