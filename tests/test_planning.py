"""The planner (issue 4): Task, translation model, the three searches, the checker, Plan output.

Runs against hand-made corpora and count-based Scorers (tests/test_planning_fixtures.py), so it
needs neither the n-gram engine nor the default corpus (see test_planning_acceptance.py).
"""

from __future__ import annotations

import ast
import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest
from omegaconf import OmegaConf

from motionlm.corpus import PoseCorpus, PoseSentence
from motionlm.errors import ConfigError, InvalidRecordError, NoPlanFound, NotFittedError, TaskError
from motionlm.planning import (ContactWindow, Plan, Problem, Task, TranslationModel, assert_valid, astar, beam,
                               best_first, build_heuristic, paper_task, plan, validate)
from motionlm.planning.options import planner_options
from motionlm.pipeline.plan import run_plan
from motionlm.planning.search import optimistic_lm_costs
from motionlm.planning.task import neutral_token
from test_planning_fixtures import BigramScorer, TrigramScorer, walk_corpus

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def corpus() -> PoseCorpus:
    return walk_corpus(n_motions=60, seed=0)


@pytest.fixture(scope="module")
def tm(corpus) -> TranslationModel:
    return TranslationModel().fit(corpus)


@pytest.fixture(scope="module", params=["bigram", "trigram"])
def lm(request, corpus):
    return BigramScorer(corpus.token_lists()) if request.param == "bigram" else TrigramScorer(corpus.token_lists())


def short_task(**kw) -> Task:
    base = dict(name="short", distance_m=2.5, windows=(ContactWindow("RH", 0.5, 1.8),))
    base.update(kw)
    return Task(**base)


# ---- Task ---------------------------------------------------------------------------------


class TestTask:
    def test_paper_presets_match_the_paper(self):
        t1, t2, t3 = paper_task(1), paper_task(2), paper_task(3)
        assert (t1.distance_m, t2.distance_m, t3.distance_m) == (6.0, 8.0, 6.0)
        assert t1.allowed_limbs(2.0) == ("LF", "RF", "RH") and t1.allowed_limbs(3.5) == ("LF", "RF")
        assert t2.allowed_limbs(5.0) == ("LF", "RF", "LH") and t2.allowed_limbs(2.0) == ("LF", "RF", "RH")
        assert t3.allowed_limbs(3.0) == ("LF", "RF", "LH", "RH") and t3.allowed_limbs(1.9) == ("LF", "RF")

    @pytest.mark.parametrize("n", [1, 2, 3])
    def test_yaml_presets_equal_the_library_presets(self, n):
        from conftest import compose_app

        t = Task.from_config(compose_app("plan", [f"task=paper_task{n}"])["task"])
        lib = paper_task(n)
        assert (t.name, t.distance_m, t.windows, dict(t.max_hold_m)) == (lib.name, lib.distance_m, lib.windows,
                                                                          dict(lib.max_hold_m))
        assert t.start_token == t.end_token == "neutral"

    def test_windows_are_closed_intervals(self):
        t = paper_task(1)
        assert "RH" in t.allowed_limbs(1.0) and "RH" in t.allowed_limbs(3.0)
        assert "RH" not in t.allowed_limbs(0.999) and "RH" not in t.allowed_limbs(3.001)

    def test_penalty_counts_available_unused_limbs(self):
        t = paper_task(1)  # Table III: LF_1 at 0.07 m -> -2, LF_3 at 1.49 m -> -4, LFRFRH_2 at 1.00 m -> 0
        assert t.penalty("LF_1", 0.07) == 2.0
        assert t.penalty("LF_3", 1.49) == 4.0
        assert t.penalty("LFRFRH_2", 1.0) == 0.0
        assert t.penalty("LFRF_1", 4.0) == 0.0

    def test_task_is_immutable_and_hashable(self):
        t = paper_task(2)
        with pytest.raises(dataclasses.FrozenInstanceError):
            t.distance_m = 3.0  # type: ignore[misc]
        with pytest.raises(TypeError):
            t.max_hold_m["RH"] = 9.0  # type: ignore[index]
        assert hash(t) == hash(paper_task(2)) and t == paper_task(2)

    @pytest.mark.parametrize("kwargs, fragment", [
        (dict(distance_m=-1.0), "distance_m must be a finite number > 0"),
        (dict(distance_m=0.0), "distance_m must be a finite number > 0"),
        (dict(distance_m=float("nan")), "distance_m must be a finite number > 0"),
        (dict(distance_m=6.0, windows=(ContactWindow("RH", 5.0, 7.0),)), "ends outside the walk of 6.0 m"),
        (dict(distance_m=6.0, start_token="LFRF1"), "start_token: 'LFRF1' is not a shape-pose token"),
        (dict(distance_m=6.0, end_token="XX_1"), "end_token: 'XX_1' is not a shape-pose token"),
        (dict(distance_m=6.0, start_token="LFRFRH_1"), "start_token LFRFRH_1 uses ('RH',), not available at 0 m"),
        (dict(distance_m=6.0, max_hold_m={"LX": 1.0}), "max_hold_m names unknown limbs ['LX']"),
        (dict(distance_m=6.0, max_hold_m={"LF": -1.0}), "max_hold_m[LF] must be a number >= 0"),
        (dict(distance_m=6.0, penalty_per_unused_contact=-2), "penalty_per_unused_contact must be"),
        (dict(distance_m=6.0, robot_height_m=0.0), "robot_height_m must be > 0"),
    ])
    def test_contradictory_tasks_are_refused(self, kwargs, fragment):
        with pytest.raises(TaskError) as exc:
            Task(name="bad", **kwargs)
        assert fragment in str(exc.value)

    @pytest.mark.parametrize("window, fragment", [
        (("RH", -1.0, 2.0), "start_m=-1.0 is before the start of the walk"),
        (("RH", 3.0, 2.0), "end_m=2.0 < start_m=3.0"),
        (("RX", 1.0, 2.0), "ContactWindow.limb must be one of"),
    ])
    def test_bad_windows_are_refused(self, window, fragment):
        with pytest.raises(TaskError, match=fragment.replace("(", r"\(").replace("[", r"\[")):
            ContactWindow(*window)

    def test_from_config_refuses_unknown_keys_and_bad_windows(self):
        with pytest.raises(TaskError, match=r"task.distance: Key 'distance' not in 'Task'"):
            Task.from_config({"distance": 6.0})
        with pytest.raises(TaskError, match="task.distance_m: Structured config of type `Task` has missing mandatory value"):
            Task.from_config({"name": "x"})
        with pytest.raises(TaskError, match="task.distance_m: Value 'far' of type 'str' could not be converted to Float"):
            Task.from_config({"distance_m": "far"})
        with pytest.raises(TaskError, match=r"Key 'start' not in 'ContactWindow'"):
            Task.from_config({"distance_m": 6.0, "windows": [{"limb": "RH", "start": 1.0, "end_m": 2.0}]})

    def test_foot_window_replaces_the_floor_default(self):
        t = Task(distance_m=4.0, windows=(ContactWindow("LF", 0.0, 4.0),))
        assert "LF" not in t.allowed_limbs(4.5) and "RF" in t.allowed_limbs(4.5)

    def test_neutral_resolves_to_the_side_by_side_double_foot_pose(self):
        reps = {"LFRF_1": np.r_[0.3, 0.1, -0.9, -0.2, -0.1, -0.9, np.zeros(6)],
                "LFRF_2": np.r_[0.02, 0.1, -0.9, -0.01, -0.1, -0.9, np.zeros(6)],
                "LF_1": np.r_[0.0, 0.1, -0.9, 0.0, -0.1, -0.9, np.zeros(6)]}
        assert neutral_token(reps) == "LFRF_2"
        t = Task(distance_m=3.0, start_token="neutral", end_token="neutral").resolve_neutral(reps)
        assert (t.start_token, t.end_token) == ("LFRF_2", "LFRF_2")
        assert paper_task(2, reps).start_token == "LFRF_2" and paper_task(2).start_token == "LFRF_1"
        with pytest.raises(TaskError, match="no LFRF shape pose"):
            neutral_token({"LF_1": np.zeros(12)})
        # feet together but well ahead of a pelvis pushed back by a forward lean is not the stance
        leaning = {"LFRF_1": np.r_[0.15, 0.1, -0.8, 0.149, -0.1, -0.8, np.zeros(6)],
                   "LFRF_2": np.r_[0.03, 0.1, -0.9, 0.036, -0.1, -0.9, np.zeros(6)]}
        assert neutral_token(leaning) == "LFRF_2"


# ---- translation model --------------------------------------------------------------------


class TestTranslation:
    def test_means_of_the_observed_transitions(self, corpus, tm):
        df = corpus.transitions()
        for row in df.itertuples():
            assert tm.translation_m(row.origin, row.destination) == pytest.approx(row.mean_m)
        assert tm.translation_m("LF_1", "LFLH_1") is None  # never observed: not expanded
        assert tm.subject_height_m_ == pytest.approx(1.80)

    def test_robot_height_scales_translations(self, tm):
        assert tm.scale(None) == 1.0
        assert tm.scale(0.9) == pytest.approx(0.5)

    def test_smaller_robot_needs_more_steps(self, tm, corpus):
        lm = BigramScorer(corpus.token_lists())
        full = astar(Problem(short_task(), lm, tm))
        half = astar(Problem(short_task(robot_height_m=0.9), lm, tm))
        assert half.translation_scale == pytest.approx(0.5)
        assert len(half.tokens) > len(full.tokens)
        assert validate(half, short_task(robot_height_m=0.9), translation=tm, scorer=lm) == []

    def test_unfitted_model_raises(self):
        with pytest.raises(NotFittedError, match="not fitted yet"):
            TranslationModel().translation_m("LFRF_1", "LF_1")

    def test_corpus_without_positions_is_refused(self):
        c = PoseCorpus([PoseSentence.from_tokens(["LFRF_1", "LF_1", "LFRF_1"])])
        with pytest.raises(ConfigError, match="no transition with a known CoM translation"):
            TranslationModel().fit(c)

    def test_geometric_estimate_for_unseen_transitions(self, corpus):
        reps = {"LFRF_1": np.r_[0.0, 0.1, -0.9, 0.0, -0.1, -0.9, np.zeros(6)],
                "LF_1": np.r_[-0.2, 0.1, -0.9, 0.1, -0.1, -0.7, np.zeros(6)],
                "LFLH_1": np.r_[-0.3, 0.1, -0.9, 0.0, -0.1, -0.7, 0.3, 0.3, 0.0, 0.0, 0.0, 0.0]}
        with pytest.raises(ConfigError, match="needs the catalogue's representatives"):
            TranslationModel(geometric_estimate=True).fit(corpus)
        tm = TranslationModel(geometric_estimate=True).fit(corpus, representatives=reps)
        # LF stays: the pelvis moves by x_LF(origin) - x_LF(destination) = -0.2 - (-0.3)
        assert tm.translation_m("LF_1", "LFLH_1") == pytest.approx(0.1)
        assert tm.is_estimated("LF_1", "LFLH_1") and not tm.is_estimated("LFRF_1", "LF_1")
        assert tm.translation_m("LFLH_1", "LFRF_1") is None  # negative estimate: none


# ---- search ---------------------------------------------------------------------------------


def _all_strategies(problem):
    return {"best_first": best_first(problem), "astar": astar(problem), "beam": beam(problem)}


class TestSearch:
    @pytest.mark.parametrize("task", [short_task(), paper_task(1), paper_task(2), paper_task(3)], ids=lambda t: t.name)
    def test_every_strategy_gives_a_valid_plan(self, task, lm, tm):
        for name, p in _all_strategies(Problem(task, lm, tm)).items():
            assert validate(p, task, translation=tm, scorer=lm) == [], name
            assert p.tokens[0] == task.start_token and p.tokens[-1] == task.end_token
            assert p.distance_m >= task.distance_m

    @pytest.mark.parametrize("task", [short_task(), paper_task(1), paper_task(3)], ids=lambda t: t.name)
    def test_astar_equals_the_exhaustive_optimum(self, task, lm, tm):
        problem = Problem(task, lm, tm)
        exact = best_first(problem, prune_period=0, max_iterations=400_000)
        merged = best_first(problem, prune_period=0, merge_states=True)
        a = astar(problem)
        assert a.score == pytest.approx(exact.score, abs=1e-9)
        assert merged.score == pytest.approx(exact.score, abs=1e-9)
        assert merged.stats.iterations <= exact.stats.iterations
        if task.name.startswith("paper"):  # the paper-sized walks: A* takes >= 10x fewer paths
            assert a.stats.iterations * 10 <= exact.stats.iterations

    def test_astar_without_heuristic_is_still_exact(self, lm, tm):
        problem = Problem(short_task(), lm, tm)
        assert astar(problem, heuristic="none").score == pytest.approx(astar(problem).score, abs=1e-9)
        assert astar(problem, heuristic="penalty").score == pytest.approx(astar(problem).score, abs=1e-9)

    def test_heuristic_is_admissible_at_the_start(self, lm, tm):
        problem = Problem(paper_task(1), lm, tm)
        p = astar(problem)
        h = build_heuristic(problem)
        cost_to_go = -(p.score) - (p.start_penalty - p.start_log10_prob)
        assert h((-1, -1, -1, problem.start_id), 0.0) <= cost_to_go + 1e-9
        for ctx in (1, 2, 4):  # every context length gives a bound, longer ones are tighter
            assert build_heuristic(problem, context=ctx)((-1, -1, -1, problem.start_id), 0.0) <= cost_to_go + 1e-9
        assert h.kind == "lm+penalty"

    def test_heuristic_falls_back_without_enumerable_states(self, lm, tm):
        problem = Problem(paper_task(1), lm, tm)
        assert optimistic_lm_costs(problem, max_states=2) is None
        assert build_heuristic(problem, "auto", max_states=2).kind == "penalty"
        with pytest.raises(ConfigError, match="more than 2 reachable states"):
            build_heuristic(problem, "lm", max_states=2)

    def test_same_plan_every_time(self, corpus, tm):
        for strategy in ("best_first", "astar", "beam"):
            runs = [plan(paper_task(2), BigramScorer(corpus.token_lists()), tm, strategy=strategy).to_dict()
                    for _ in range(2)]
            for r in runs:
                r["stats"].pop("time_s"), r["stats"].pop("heuristic_time_s")
            assert runs[0] == runs[1]

    def test_the_heuristic_is_kept_by_its_problem_and_can_be_passed_on(self, corpus, tm):
        import gc
        import weakref

        from motionlm.planning import search

        lm = BigramScorer(corpus.token_lists())
        problem = Problem(paper_task(1), lm, tm)
        h = build_heuristic(problem)
        assert build_heuristic(problem) is h and list(problem.heuristics.values()) == [h]
        again = Problem(paper_task(1), lm, tm)  # the same task, scorer and translation: h fits
        assert h.fits(again) and not again.heuristics
        given = astar(again, heuristic=h)
        assert not again.heuristics and given.stats.heuristic == h.kind
        assert given.to_dict()["tokens"] == astar(problem).to_dict()["tokens"]
        lm.calls = 0
        p = plan(paper_task(1), lm, tm, strategy="beam", heuristic=h)
        assert p.complete and lm.calls == p.stats.lm_calls  # the beam's own calls: no state enumeration
        with pytest.raises(ConfigError, match="built for another problem"):
            astar(Problem(paper_task(3), lm, tm), heuristic=h)
        with pytest.raises(ConfigError, match="built for another problem"):
            beam(Problem(paper_task(1), BigramScorer(corpus.token_lists()), tm), heuristic=h)
        # no module-level cache: a scorer nothing else holds is freed with its problem
        assert not any(isinstance(v, dict) and "CACHE" in k for k, v in vars(search).items())
        scorer = BigramScorer(corpus.token_lists())
        ref = weakref.ref(scorer)
        astar(Problem(paper_task(1), scorer, tm))
        del scorer
        gc.collect()
        assert ref() is None

    def test_beam_scores_the_frontier_in_one_call_per_step(self, corpus, tm):
        lm = BigramScorer(corpus.token_lists())
        problem = Problem(paper_task(1), lm, tm)
        build_heuristic(problem)  # cached: its enumeration calls are not the beam's
        lm.calls = 0
        p = beam(problem, width=8)
        assert lm.calls == p.stats.lm_calls <= p.stats.iterations + 1

    def test_wider_beam_is_never_worse(self, lm, tm):
        problem = Problem(paper_task(3), lm, tm)
        assert beam(problem, width=64).score >= beam(problem, width=2).score - 1e-9
        assert beam(problem, width=64).score <= astar(problem).score + 1e-9

    def test_pruning_parameters_are_checked(self, lm, tm):
        problem = Problem(short_task(), lm, tm)
        with pytest.raises(ConfigError, match="prune_period must be an int >= 0"):
            best_first(problem, prune_period=-1)
        with pytest.raises(ConfigError, match="width must be an int >= 1"):
            beam(problem, width=0)
        with pytest.raises(ConfigError, match="max_iterations must be an int >= 1"):
            astar(problem, max_iterations=0)
        with pytest.raises(ConfigError, match="strategy must be one of"):
            plan(short_task(), lm, tm, strategy="dfs")


class TestNoPlanFound:
    def test_end_unreachable(self, corpus, lm):
        extra = PoseSentence(tokens=("LFRF_9", "LF_1"), com_world_m=np.array([[0, 0, 1], [0.1, 0, 1.0]]),
                             start_s=np.zeros(2), end_s=np.ones(2))
        c = PoseCorpus(list(corpus.sentences) + [extra])
        tm = TranslationModel().fit(c)
        lm2 = BigramScorer(c.token_lists())
        for strategy in ("best_first", "astar", "beam"):
            with pytest.raises(NoPlanFound, match="end pose LFRF_9 is unreachable") as exc:
                plan(short_task(end_token="LFRF_9"), lm2, tm, strategy=strategy)
            assert exc.value.reason == "end_unreachable"

    def test_distance_unreachable_across_a_gap_in_the_floor(self, lm, tm):
        gap = (ContactWindow("LF", 0.0, 1.0), ContactWindow("LF", 2.5, 4.0),
               ContactWindow("RF", 0.0, 1.0), ContactWindow("RF", 2.5, 4.0))
        task = Task(name="gap", distance_m=4.0, windows=gap)
        for strategy in ("best_first", "astar", "beam"):
            with pytest.raises(NoPlanFound, match="cannot be covered") as exc:
                plan(task, lm, tm, strategy=strategy)
            assert exc.value.reason == "distance_unreachable"

    def test_hold_limit_impossible(self, lm, tm):
        task = short_task(max_hold_m={"LF": 0.01, "RF": 0.01})
        for strategy in ("best_first", "astar"):
            with pytest.raises(NoPlanFound, match="hold limit") as exc:
                plan(task, lm, tm, strategy=strategy)
            assert exc.value.reason == "hold_limit"

    def test_budget_spent_carries_the_best_partial_path(self, lm, tm):
        for strategy, kw in (("best_first", {}), ("astar", {"heuristic": "none"}), ("beam", {})):
            with pytest.raises(NoPlanFound, match="iteration budget of 5 is spent") as exc:
                plan(paper_task(1), lm, tm, strategy=strategy, max_iterations=5, **kw)
            assert exc.value.reason == "budget"
            part = exc.value.best_partial
            assert isinstance(part, Plan) and not part.complete and part.tokens[0] == "LFRF_1"

    def test_unknown_tokens_are_task_errors(self, lm, tm):
        with pytest.raises(TaskError, match="start_token 'LFRF_7' is not in the model's vocabulary"):
            Problem(short_task(start_token="LFRF_7"), lm, tm)
        with pytest.raises(TaskError, match="resolve it first"):
            Problem(short_task(start_token="neutral"), lm, tm)


# ---- checker ------------------------------------------------------------------------------


class TestValidate:
    @pytest.fixture()
    def good(self, corpus, tm):
        lm = BigramScorer(corpus.token_lists())
        return astar(Problem(paper_task(1), lm, tm)), lm

    def test_accepts_the_plan(self, good, tm):
        p, lm = good
        assert validate(p, paper_task(1), translation=tm, scorer=lm) == []
        assert_valid(p, paper_task(1), translation=tm, scorer=lm)

    def test_detects_a_wrong_end_and_a_short_walk(self, good):
        p, _ = good
        errs = validate(p, dataclasses.replace(paper_task(1), distance_m=6.0, end_token="LF_1"))
        assert any("w_n is LFRF_1, the task ends in LF_1" in e for e in errs)
        errs = validate(p, dataclasses.replace(paper_task(1), distance_m=6.0 + 1.0))
        assert any("covers" in e for e in errs)

    def test_detects_a_hand_outside_its_window(self, good):
        p, _ = good
        moved = dataclasses.replace(paper_task(1), windows=(ContactWindow("RH", 4.0, 5.0),))
        errs = validate(p, moved)
        assert any("uses RH, not available there" in e for e in errs)

    def test_detects_a_broken_hold_limit(self, good):
        p, _ = good
        errs = validate(p, dataclasses.replace(paper_task(1), max_hold_m={"LF": 0.2, "RF": 0.2}))
        assert any("holds one contact" in e for e in errs)

    def test_detects_tampered_numbers(self, good, tm):
        p, lm = good
        s = p.steps[3]
        bad = dataclasses.replace(p, steps=p.steps[:3] + (dataclasses.replace(s, translation_m=s.translation_m + 0.1,
                                                                                 log10_prob=0.0),) + p.steps[4:])
        errs = validate(bad, paper_task(1), translation=tm, scorer=lm)
        assert any("step 4: translation" in e for e in errs)
        assert any("step 4: log10 prob" in e for e in errs)
        assert any("the translations sum to" in e for e in errs)
        with pytest.raises(InvalidRecordError, match="plan for task paper_task1 is invalid"):
            assert_valid(bad, paper_task(1), translation=tm, scorer=lm)


# ---- Plan output ----------------------------------------------------------------------------


class TestPlanOutput:
    def test_table3_columns_and_markdown(self, corpus, tm):
        p = astar(Problem(paper_task(1), BigramScorer(corpus.token_lists()), tm))
        df = p.to_dataframe()
        assert list(df.columns) == ["Origin Pose", "Destination P.", "Transl.", "Dist.", "LM Prob.", "Pen."]
        assert len(df) == len(p.tokens) - 1 and df.index[0] == 1
        assert df["Dist."].iloc[-1] == pytest.approx(p.distance_m)
        assert ((df["LM Prob."] > 0) & (df["LM Prob."] <= 1)).all() and (df["Pen."] <= 0).all()
        md = p.to_markdown()
        assert sum(line.startswith("| ") for line in md.splitlines()) == len(df) + 1 and "astar:" in md and "iterations" in md
        assert p.score == pytest.approx(p.log10_prob - p.penalty)

    def test_json_roundtrip(self, corpus, tm, tmp_path):
        p = astar(Problem(paper_task(3), BigramScorer(corpus.token_lists()), tm))
        p.save_json(tmp_path / "plan.json")
        q = Plan.read_json(tmp_path / "plan.json")
        assert q == p

    def test_bad_plan_json_names_the_file(self, tmp_path):
        f = tmp_path / "plan.json"
        f.write_text(json.dumps({"format": "other"}))
        with pytest.raises(InvalidRecordError, match=r"plan.json: not a motionlm.Plan version 1 record"):
            Plan.read_json(f)
        f.write_text("{not json")
        with pytest.raises(InvalidRecordError, match="cannot read Plan JSON"):
            Plan.read_json(f)

    def test_run_plan_writes_the_run_directory(self, corpus, tm, tmp_path):
        lm = BigramScorer(corpus.token_lists())
        m = run_plan(task=paper_task(2), scorer=lm, translation=tm, planner_cfg={"strategy": "astar"},
                     run_dir=tmp_path, model_kind="ngram", config={"seed": 0})
        for name in ("plan.md", "plan.json", "plan.png", "metrics.json"):
            assert (tmp_path / name).stat().st_size > 0
        saved = json.loads((tmp_path / "metrics.json").read_text())
        assert saved["status"] == "ok" and saved["schema"] == 1 and saved["plan"]["valid"]
        assert saved["plan"]["tokens"] == m["plan"]["tokens"] and "provenance" in saved

    def test_run_plan_records_a_failure(self, corpus, tm, tmp_path):
        lm = BigramScorer(corpus.token_lists())
        m = run_plan(task=paper_task(1), scorer=lm, translation=tm,
                     planner_cfg={"strategy": "best_first", "max_iterations": 3}, run_dir=tmp_path,
                     model_kind="ngram")
        assert m["status"] == "failed" and m["reason"] == "budget" and m["plan"]["complete"] is False
        saved = json.loads((tmp_path / "metrics.json").read_text())
        assert saved["kind"] == "plan" and saved["status"] == "failed" and saved["reason"] == "budget"
        assert "mean_ppl" not in saved and "folds" not in saved

    def test_planner_configs_are_checked(self):
        from conftest import compose_app
        from motionlm.planning.options import PLANNER_OPTIONS

        for name in ("best_first", "astar", "beam"):
            cfg = compose_app("plan", [f"planner={name}"])["planner"]
            assert planner_options(cfg) == planner_options(PLANNER_OPTIONS[name]())  # conf/planner = the defaults
        with pytest.raises(ConfigError, match=r"planner.widht: Key 'widht' not in 'BeamOptions'"):
            planner_options({"strategy": "beam", "widht": 3})
        with pytest.raises(ConfigError, match=r"planner.width must be >= 1, got 0"):
            planner_options({"strategy": "beam", "width": 0})
        with pytest.raises(ConfigError, match=r"planner.cell_m: Value 'wide' of type 'str' could not be converted"):
            planner_options({"strategy": "astar", "cell_m": "wide"})


def test_planning_sees_models_only_through_the_scorer_protocol():
    allowed_lm = {"motionlm.lm.scoring", "motionlm.lm.crossval"}
    for path in (ROOT / "motionlm" / "planning").glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else (
                [node.module] if isinstance(node, ast.ImportFrom) and node.module else [])
            for n in names:
                if n.startswith("motionlm.lm"):
                    assert n in allowed_lm, f"{path.name} imports {n}"


def test_paper_penalty_reproduces_table3_pen_column():
    # rows of the paper's Table III (destination, distance, Pen.) that follow the 2-per-limb rule
    rows = [("LF_1", 0.07, -2), ("LFRF_2", 0.32, 0), ("RF_4", 0.41, -2), ("LFRFRH_2", 1.00, 0), ("LFRH_4", 1.11, -2),
            ("LF_3", 1.49, -4), ("LFRFRH_5", 2.01, 0), ("RFRH_2", 2.10, -2), ("LFRH_1", 3.42, -2), ("LF_2", 5.80, -2)]
    t = paper_task(1)
    for tok, x, pen in rows:
        assert -t.penalty(tok, x) == pen, (tok, x)
    assert math.isclose(t.penalty_per_unused_contact, 2.0)


def test_plan_app_config_composes():
    from hydra import compose, initialize_config_dir

    with initialize_config_dir(version_base="1.3", config_dir=str(ROOT / "conf")):
        cfg = compose(config_name="plan", overrides=["task=paper_task3", "planner=beam"])
    task = Task.from_config(OmegaConf.to_container(cfg.task))
    assert task == paper_task(3).__class__(**{**paper_task(3).__dict__, "start_token": "neutral",
                                              "end_token": "neutral"})
    assert planner_options(OmegaConf.to_container(cfg.planner))[0] == "beam"
    assert cfg.model.kind == "ngram" and cfg.seed == 0
