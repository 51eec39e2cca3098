"""The compiled bound (motionlm/planning/_cbound.c, issue 14): the heuristic's table H is, bit for
bit, the one of the numpy dynamic programme it replaced (kept here as the reference), on the paper
tasks, a 12 m long walk, hand and table windows, cells wider than a step (rows that iterate to a
fixed point), re-plans (``from_m``, ``previous``) and random tasks; the state enumeration and the
bound's graph are shared by the Problems of one model. Hand-made corpus and count-based Scorers
(tests/test_planning_fixtures.py)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from motionlm.planning import ContactWindow, Problem, TranslationModel, astar, build_heuristic, long_walk_task, paper_task
from motionlm.planning import search
from motionlm.planning.search import Heuristic, optimistic_lm_costs
from motionlm.planning.task import POSITION_TOL_M
from test_planning_properties import CORPUS, MODELS, TM, feasible_tasks

SETTINGS = settings(max_examples=12, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
INF = math.inf


# ---------------------------------------------------------------------------------------------
# the reference: the numpy DP of search.Heuristic before it moved to C (commit 3577ccc)


def _np_min_penalty_rows(problem, pen_of_mask, K, cell_m):
    look, D = problem.allowed, problem.distance_m
    by_masks = {}

    def row(lo, hi):
        masks = frozenset(look.masks_in(lo, hi))
        r = by_masks.get(masks)
        if r is None:
            r = by_masks[masks] = np.min([pen_of_mask[m] for m in masks], axis=0)
        return r

    out = np.empty((K + 1, pen_of_mask.shape[1]))
    out[0] = row(D - POSITION_TOL_M, max(look.bps[-1], D) + 1.0)
    for j in range(K):
        out[j + 1] = row(max(D - (j + 1) * cell_m, 0.0), D - j * cell_m)
    return out


def _np_dp_rows(H, G, MP, src, dst, t, c, cell_m, first=0, last=None):
    if src.size == 0:
        return
    order = np.argsort(src, kind="stable")
    src, dst, t, c = src[order], dst[order], t[order], c[order]
    usrc, starts = np.unique(src, return_index=True)
    N = H.shape[1]
    Gf = G.reshape(-1)
    zeros = np.zeros_like(src)
    if first == 0:
        _np_fixed_point(H, G, MP, 0, src, dst, c, zeros, zeros, zeros, usrc, starts)
    K = H.shape[0] - 1 if last is None else last
    for k0 in range(max(first, 1) - 1, K, 32):
        ks = np.arange(k0, min(k0 + 32, K))[:, None]
        r_lo, r_hi = ks * cell_m - t, (ks + 1) * cell_m - t
        jlo = np.where(r_lo <= POSITION_TOL_M, -1, np.floor(r_lo / cell_m)).astype(np.int64)
        jhi = np.where(r_hi <= POSITION_TOL_M, -1, np.ceil(r_hi / cell_m) - 1).astype(np.int64)
        jhi = np.maximum(jhi, jlo)
        jmid = np.minimum(jlo + 1, jhi)
        f0, f1, f2 = (jlo + 1) * N + dst, (jmid + 1) * N + dst, (jhi + 1) * N + dst
        for i, k in enumerate(range(k0, k0 + len(ks))):
            row = k + 1
            if jhi[i].max() + 1 >= row:
                _np_fixed_point(H, G, MP, row, src, dst, c, jlo[i] + 1, jmid[i] + 1, jhi[i] + 1, usrc, starts)
                continue
            val = c + np.minimum(np.minimum(Gf[f0[i]], Gf[f1[i]]), Gf[f2[i]])
            H[row, usrc] = np.minimum(H[row, usrc], np.minimum.reduceat(val, starts))
            G[row] = MP[row] + H[row]


def _np_fixed_point(H, G, MP, row, src, dst, c, i0, i1, i2, usrc, starts):
    val = c + np.minimum(np.minimum(G[i0, dst], G[i1, dst]), G[i2, dst])
    H[row, usrc] = np.minimum(H[row, usrc], np.minimum.reduceat(val, starts))
    G[row] = MP[row] + H[row]
    intra = (i0 == row) | (i1 == row) | (i2 == row)
    if not intra.any():
        return
    for _ in range(H.shape[1] + 1):
        val = c[intra] + np.minimum(np.minimum(G[i0[intra], dst[intra]], G[i1[intra], dst[intra]]),
                                    G[i2[intra], dst[intra]])
        new = H[row].copy()
        np.minimum.at(new, src[intra], val)
        if np.array_equal(new, H[row]):
            return
        H[row] = new
        G[row] = MP[row] + new
    raise AssertionError("the reference did not converge")


def reference_bound(problem, lm_costs, *, cell_m=0.01, context=3, from_m=0.0, previous=None):
    """(H, ctx index, MPt) as the numpy Heuristic built them; ``previous``: a reference result."""
    D, V = problem.distance_m, len(problem.vocab)
    K = int(math.floor(D / cell_m)) + 1
    context = context if lm_costs is not None else 1
    ctx_index, ctx_last = {}, []

    def ctx(key):
        i = ctx_index.get(key)
        if i is None:
            i = ctx_index[key] = len(ctx_last)
            ctx_last.append(key[-1])
        return i

    src, dst, tr, cst = [], [], [], []
    if lm_costs is None:
        for a, lst in enumerate(problem.succ):
            for b, t, _ in lst:
                src.append(ctx((a,))), dst.append(ctx((b,))), tr.append(t), cst.append(0.0)
    else:
        succ_t = {(a, b): t for a, lst in enumerate(problem.succ) for b, t, _ in lst}
        for (key, b), c in sorted(lm_costs.items()):
            src.append(ctx(key)), dst.append(ctx(key[1:] + (b,))), tr.append(succ_t[(key[-1], b)])
            cst.append(c)
    ctx((-1,) * (context - 1) + (problem.start_id,))
    last = np.array(ctx_last, dtype=np.int64)
    src_a, dst_a = np.array(src, dtype=np.int64), np.array(dst, dtype=np.int64)
    t_a, c_a = np.array(tr, dtype=float), np.array(cst, dtype=float)
    pen_of_mask = np.full((16, V), INF)
    unused_all = np.array([[bin(m & ~int(x) & 15).count("1") for x in problem.mask] for m in range(16)])
    for m in range(16):
        ok = ((problem.mask & ~m) == 0) & problem.usable
        pen_of_mask[m, ok] = problem.weight * unused_all[m, ok]
    MPt = _np_min_penalty_rows(problem, pen_of_mask, K, cell_m)
    last_row = K if from_m <= 0 else min(K, int(max(D - from_m, 0.0) // cell_m) + 2)
    first = 0
    if previous is not None:
        H_prev, _, MPt_prev, last_row_prev = previous
        same = np.all(MPt_prev == MPt, axis=1)
        first = int(np.argmin(same)) if not same.all() else K + 1
        first = min(first, last_row_prev + 1)
    MP = MPt[:, last]
    if first > 0:
        H, G = H_prev.copy(), MP + H_prev
    else:
        H = np.full((K + 1, len(last)), INF)
        G = np.full((K + 1, len(last)), INF)
        H[0, last == problem.end_id] = 0.0
        G[0] = MP[0] + H[0]
    if first <= last_row:
        H[first:last_row + 1] = INF
        if first == 0:
            H[0, last == problem.end_id] = 0.0
        G[first:last_row + 1] = MP[first:last_row + 1] + H[first:last_row + 1]
        _np_dp_rows(H, G, MP, src_a, dst_a, t_a, c_a, cell_m, first=first, last=last_row)
    H[last_row + 1:] = 0.0
    return H, ctx_index, MPt, last_row


def _assert_same(h: Heuristic, ref) -> None:
    H, ctx, MPt, _ = ref
    assert h._ctx == ctx and list(h._ctx) == list(ctx)  # the same contexts, numbered alike
    assert np.array_equal(h._MPt, MPt)
    assert h.H.shape == H.shape and h.H.tobytes() == H.tobytes()  # bit for bit, inf and 0 included


def _both(problem, *, context=3, cell_m=0.01, kind="auto"):
    h = build_heuristic(problem, kind, context=context, cell_m=cell_m)
    lm_costs = optimistic_lm_costs(problem, context=context) if kind != "penalty" else None
    return h, reference_bound(problem, lm_costs, cell_m=cell_m, context=context)


@pytest.mark.parametrize("n", [1, 2, 3])
@pytest.mark.parametrize("model", ["bigram", "trigram"])
def test_paper_tasks_bit_for_bit(n, model):
    for context, kind in ((3, "auto"), (2, "auto"), (1, "auto"), (3, "penalty")):
        h, ref = _both(Problem(paper_task(n), MODELS[model], TM), context=context, kind=kind)
        _assert_same(h, ref)
        assert h.kind == ("penalty" if kind == "penalty" else "lm+penalty")


def _bfs_lm_costs(problem, context, seeds=(), max_states=50_000):
    """The breadth-first enumeration optimistic_lm_costs made before it read the model graph: the
    least -log10 P(b | s) per (last ``context`` poses, b) over the reachable (state, poses) pairs."""
    scorer = problem.scorer
    s0 = scorer.advance(scorer.initial_state(), problem.start_id)
    layer = list(dict.fromkeys([(s0, (-1,) * (context - 1) + (problem.start_id,))] + [(s, tuple(c)) for s, c in seeds]))
    seen, cost = set(layer), {}
    while layer:
        nxt = []
        for (s, ctx), row in zip(layer, scorer.logprobs([s for s, _ in layer])):
            for b, _, _ in problem.succ[ctx[-1]]:
                lp = float(row[b])
                if lp == -math.inf:
                    continue
                cost[(ctx, b)] = min(cost.get((ctx, b), math.inf), -lp)
                key = (scorer.advance(s, b), ctx[1:] + (b,))
                if key not in seen:
                    seen.add(key)
                    if len(seen) > max_states:
                        return None
                    nxt.append(key)
        layer = nxt
    return cost


@pytest.mark.parametrize("model", ["bigram", "trigram"])
@pytest.mark.parametrize("context", [1, 2, 3])
def test_the_model_costs_read_from_the_search_graph_are_the_enumerations(model, context):
    # optimistic_lm_costs reads its minima off the enumerated model graph (csearch.model_graph, the
    # graph A*'s C loop searches; with seeds csearch.enumerate_graph): the breadth-first
    # enumeration's values, node limits included
    problem = Problem(paper_task(1), MODELS[model], TM)
    bfs = _bfs_lm_costs(problem, context)
    assert optimistic_lm_costs(problem, context=context) == bfs and bfs
    graph = search.csearch.model_graph(problem, context=context)
    assert optimistic_lm_costs(problem, context=context, max_states=len(graph.keys) - 1) is None  # over the limit
    assert optimistic_lm_costs(problem, context=context, max_states=len(graph.keys)) == bfs
    lm = problem.scorer
    seed = (lm.advance(lm.advance(lm.initial_state(), problem.start_id), problem.start_id),
            (-1,) * (context - 1) + (problem.start_id,))
    assert optimistic_lm_costs(problem, context=context, seeds=[seed]) == _bfs_lm_costs(problem, context, [seed])


def test_a_twelve_metre_walk_bit_for_bit():
    task = dataclasses.replace(long_walk_task(12.0), start_token="LFRF_1", end_token="LFRF_1")
    problem = Problem(task, MODELS["bigram"], TM)
    h, ref = _both(problem, context=3)
    _assert_same(h, ref)
    assert h.K == 1201 and np.isfinite(h(tuple([-1, -1, problem.start_id]), 0.0))


@pytest.mark.parametrize("cell_m", [0.0025, 0.04, 0.25, 1.0])
def test_hand_and_table_windows_and_cells_wider_than_a_step(cell_m):
    # cells of 0.25 m and 1 m are wider than most steps: rows an edge lands in itself, iterated
    # to their fixed point; a window bound inside a cell takes every mask it touches
    task = dataclasses.replace(paper_task(3), windows=paper_task(3).windows + (ContactWindow("LH", 0.7, 1.33),))
    for model in ("bigram", "trigram"):
        h, ref = _both(Problem(task, MODELS[model], TM), cell_m=cell_m)
        _assert_same(h, ref)


@SETTINGS
@given(task=feasible_tasks(max_distance_m=3.0), model=st.sampled_from(sorted(MODELS)),
       cell_m=st.sampled_from([0.005, 0.01, 0.0137, 0.05, 0.3]), context=st.integers(1, 3))
def test_random_tasks_bit_for_bit(task, model, cell_m, context):
    h, ref = _both(Problem(task, MODELS[model], TM), context=context, cell_m=cell_m)
    _assert_same(h, ref)


class TestReplanBounds:
    """The rows a re-plan builds (``from_m``) and reuses from the scene before (``previous``)."""

    def test_from_m_bit_for_bit(self):
        problem = Problem(paper_task(2), MODELS["trigram"], TM)
        lm_costs = optimistic_lm_costs(problem, context=3)
        for from_m in (0.4, 2.5, 5.9, 8.0):
            h = Heuristic(problem, lm_costs, context=3, from_m=from_m)
            _assert_same(h, reference_bound(problem, lm_costs, from_m=from_m))

    @pytest.mark.parametrize("windows", [(ContactWindow("RH", 1.0, 2.5),),
                                         (ContactWindow("RH", 1.0, 3.0), ContactWindow("RH", 3.5, 5.0))])
    def test_a_scene_change_reusing_the_bound_before_bit_for_bit(self, windows):
        lm, task = MODELS["trigram"], paper_task(1)
        old = Problem(task, lm, TM)
        lm_costs = optimistic_lm_costs(old, context=3)
        h_old = Heuristic(old, lm_costs, context=3)
        ref_old = reference_bound(old, lm_costs)
        new = Problem(dataclasses.replace(task, windows=windows), lm, TM)
        for from_m in (0.0, 0.8):
            h = Heuristic(new, lm_costs, context=3, from_m=from_m, previous=h_old)
            ref = reference_bound(new, lm_costs, from_m=from_m, previous=ref_old)
            _assert_same(h, ref)
            assert 0 < h.rows_computed < h.K + 1  # the rows from the change to the end were reused


class TestSharedAcrossProblems:
    def test_problems_of_one_model_share_the_enumeration_and_the_graph(self):
        search.clear_shared_bounds()
        lm = MODELS["trigram"]
        h1 = build_heuristic(Problem(paper_task(2), lm, TM))
        h2 = build_heuristic(Problem(paper_task(3), lm, TM))  # another scene, the same model
        assert h2.lm_costs is h1.lm_costs and h2._ctx is h1._ctx
        assert astar(Problem(paper_task(3), lm, TM), heuristic=h2).score == \
            astar(Problem(paper_task(3), lm, TM), heuristic="auto").score

    def test_another_model_or_a_refitted_translation_model_is_not_shared(self):
        search.clear_shared_bounds()
        h1 = build_heuristic(Problem(paper_task(2), MODELS["trigram"], TM))
        h2 = build_heuristic(Problem(paper_task(2), MODELS["bigram"], TM))
        tm = TranslationModel().fit(CORPUS)
        h3 = build_heuristic(Problem(paper_task(2), MODELS["trigram"], tm))
        assert h2.lm_costs is not h1.lm_costs and h3.lm_costs is not h1.lm_costs
        assert h3.lm_costs == h1.lm_costs and h3.H.tobytes() == h1.H.tobytes()  # equal models, equal bounds
        tm.fit(CORPUS)  # refitted in place: its table is a new dict, the old entry no longer applies
        h4 = build_heuristic(Problem(paper_task(2), MODELS["trigram"], tm))
        assert h4.lm_costs is not h3.lm_costs and h4.lm_costs == h3.lm_costs


    def test_a_replans_seeded_enumeration_is_not_kept(self):
        search.clear_shared_bounds()
        lm = MODELS["trigram"]
        problem = Problem(paper_task(1), lm, TM)
        h0 = build_heuristic(problem)
        kept = len(search.csearch._SHARED)
        seed = (lm.advance(lm.advance(lm.initial_state(), problem.start_id), problem.start_id),
                (-1, problem.start_id, problem.start_id))
        h = build_heuristic(problem, from_m=0.5, seeds=[seed])
        assert len(search.csearch._SHARED) == kept and h.lm_costs is not h0.lm_costs
        ref = reference_bound(problem, optimistic_lm_costs(problem, context=3, seeds=[seed]), from_m=0.5)
        _assert_same(h, ref)


def test_the_kernel_refuses_arrays_of_the_wrong_kind():
    from motionlm.planning import _cbound

    H = np.zeros((3, 2))
    ok = dict(MPt=np.zeros((3, 1)), last=np.zeros(2, np.int64), t_u=np.ones(1), tgt_dst=np.zeros(1, np.int64),
              tgt_tu=np.zeros(1, np.int64), e_start=np.array([0, 1, 1], np.int64), e_tgt=np.zeros(1, np.int64),
              e_c=np.zeros(1))
    _cbound.dp_rows(H, *ok.values(), 0.5, POSITION_TOL_M, 0, 2)
    with pytest.raises(TypeError, match="e_c must be a contiguous float64"):
        _cbound.dp_rows(H, *list(ok.values())[:-1], np.zeros(1, np.float32), 0.5, POSITION_TOL_M, 0, 2)
    with pytest.raises(ValueError, match="e_start must be"):
        _cbound.dp_rows(H, *list(ok.values())[:5], np.array([0, 2, 1], np.int64), ok["e_tgt"], ok["e_c"],
                        0.5, POSITION_TOL_M, 0, 2)
    with pytest.raises(ValueError, match="rows out of range"):
        _cbound.dp_rows(H, *ok.values(), 0.5, POSITION_TOL_M, 0, 3)


@pytest.mark.parametrize("context", [1, 2, 3])
def test_the_bound_graph_from_the_enumerations_arrays_is_the_one_from_its_dict(context):
    # csearch.LMCosts hands _bound_graph its sorted arrays; a plain dict of the same pairs (a
    # caller's own) goes through the dict path: the same contexts, numbering, edges and targets
    problem = Problem(paper_task(2), MODELS["trigram"], TM)
    costs = optimistic_lm_costs(problem, context=context)
    assert isinstance(costs, search.csearch.LMCosts) and not costs.table_keys.flags.writeable
    assert dict(costs) == costs and len(dict(costs)) == len(costs) == len(costs.table_costs)
    assert list(map(tuple, costs.table_keys.tolist())) == sorted(k + (b,) for k, b in dict(costs))
    a, b = search._bound_graph(problem, costs, context), search._bound_graph(problem, dict(costs), context)
    assert a.ctx == b.ctx and list(a.ctx) == list(b.ctx)
    for name in ("last", "start", "tgt", "cost", "t_u", "tgt_dst", "tgt_tu"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    with pytest.raises(ValueError, match="context"):
        search._bound_graph(problem, costs, context + 1)


def test_contexts_too_wide_to_pack_are_numbered_alike():
    # _BoundGraph packs each context into one int64 where it fits, else takes numpy's row unique:
    # pose ids so large that four of them do not fit give the numbering of the packed path
    keys = np.array([[5, 7, 9, 2], [7, 9, 2, 5], [5, 7, 9, 1], [3, 5, 7, 9]], dtype=np.int64)
    t, cost = np.array([0.1, 0.2, 0.3, 0.4]), np.arange(4.0)
    small = search._BoundGraph(keys, t, cost, (-1, -1, 3))
    big = search._BoundGraph(keys * 10 ** 6, t, cost, (-1, -1, 3 * 10 ** 6))
    assert [tuple(v // 10 ** 6 if v > 0 else v for v in k) for k in big.ctx] == list(small.ctx)
    assert list(big.ctx.values()) == list(small.ctx.values())
    for name in ("last", "start", "tgt", "tgt_dst", "tgt_tu"):
        assert np.array_equal(getattr(big, name) if name != "last" else big.last // 10 ** 6, getattr(small, name)), name
