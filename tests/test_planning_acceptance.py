"""Issue 4 acceptance: the paper's three tasks with the 5-gram Witten-Bell model of the default corpus.

Skipped (with the reason) until motionlm.lm.ngram and motionlm.prepare exist.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from motionlm.planning import ContactWindow, Problem, Task, TranslationModel, astar, beam, best_first, plan, validate

ROOT = Path(__file__).resolve().parents[1]

try:
    from motionlm.lm.factory import fit_scorer
    from motionlm.lm.ngram import estimate  # noqa: F401
    from conftest import default_corpus
except ImportError as exc:  # pragma: no cover - depends on the other helpers' progress
    pytest.skip(f"needs motionlm.lm.ngram and motionlm.prepare ({exc})", allow_module_level=True)


@pytest.fixture(scope="module")
def setup():
    corpus, catalogue = default_corpus(0)
    from conftest import compose_app

    model_cfg = compose_app("plan")["model"]
    assert (model_cfg["order"], model_cfg["smoothing"]) == (5, "wb")
    lm = fit_scorer(model_cfg, corpus.token_lists())
    tm = TranslationModel().fit(corpus)
    tasks = {}
    for n in (1, 2, 3):
        tasks[n] = Task.from_config(compose_app("plan", [f"task=paper_task{n}"])["task"]).resolve_neutral(
            catalogue.representatives_)
    return lm, tm, tasks


@pytest.mark.parametrize("n", [1, 2, 3])
def test_every_strategy_plans_the_paper_task(setup, n):
    lm, tm, tasks = setup
    task = tasks[n]
    problem = Problem(task, lm, tm)
    plans = {"best_first": best_first(problem), "astar": astar(problem), "beam": beam(problem)}
    for name, p in plans.items():
        assert validate(p, task, translation=tm, scorer=lm) == [], name
    assert plans["astar"].score >= max(plans["best_first"].score, plans["beam"].score) - 1e-9
    # A* needs fewer iterations than Algorithm 1 even with its pruning (10 / 0.25 m) cutting most
    # paths; by how much depends on the corpus (benchmarks/plan_bench.py prints the ratios)
    assert plans["astar"].stats.iterations < plans["best_first"].stats.iterations


SHORT_TASKS = {  # paper-like walks short enough for the unpruned, unmerged tree search
    "2.5m_RH": (2.5, (("RH", 0.5, 1.5),)),
    "2.5m_both": (2.5, (("LH", 0.5, 1.5), ("RH", 0.5, 1.5))),
    "3m_RH": (3.0, (("RH", 1.0, 2.0),)),
}


@pytest.mark.parametrize("name", sorted(SHORT_TASKS))
def test_astar_equals_the_exhaustive_optimum(setup, name):
    lm, tm, tasks = setup
    d, wins = SHORT_TASKS[name]
    task = Task(name=name, distance_m=d, windows=tuple(ContactWindow(*w) for w in wins),
                start_token=tasks[1].start_token, end_token=tasks[1].end_token)
    problem = Problem(task, lm, tm)
    exact = best_first(problem, prune_period=0, max_iterations=2_000_000, time_limit_s=60)
    a = astar(problem)
    assert a.score == pytest.approx(exact.score, abs=1e-9)
    assert validate(a, task, translation=tm, scorer=lm) == []
    assert a.stats.iterations * 10 <= exact.stats.iterations


@pytest.mark.parametrize("n", [1, 2, 3])
def test_astar_optimum_is_the_same_under_every_bound(setup, n):
    """The paper tasks are too long for the exhaustive search (it grows about 3x per 0.5 m and held
    7 GB after 5 minutes on task 1, docs/planning.md); A* under four independent admissible
    bounds must agree on the optimum."""
    lm, tm, tasks = setup
    problem = Problem(tasks[n], lm, tm)
    scores = {ctx: astar(problem, context=ctx).score for ctx in (1, 2, 3, 4)}
    assert max(scores.values()) - min(scores.values()) < 1e-9, scores


def test_same_plan_every_time(setup):
    lm, tm, tasks = setup
    a = [plan(tasks[2], lm, tm, strategy="astar").to_dict() for _ in range(2)]
    b = [plan(tasks[1], lm, tm, strategy="best_first").to_dict() for _ in range(2)]
    for runs in (a, b):
        for r in runs:
            r["stats"].pop("time_s"), r["stats"].pop("heuristic_time_s")
        assert runs[0] == runs[1]


def test_the_hydra_app_writes_the_run_directory(tmp_path):
    out = subprocess.run([sys.executable, "experiments/plan.py", "task=paper_task1", "model=ngram",
                          f"hydra.run.dir={tmp_path}"], cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    for name in ("plan.md", "plan.json", "plan.png", "metrics.json", "config.yaml"):
        assert (tmp_path / name).exists(), name
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert m["status"] == "ok" and m["plan"]["valid"] and m["kind"] == "plan" and m["model"]["kind"] == "ngram"
    # the plan is logged to TensorBoard as a figure, with its score among the hparams' metrics
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    events = sorted((tmp_path / "tb").rglob("events.out.tfevents.*"))
    assert events, "no TensorBoard event file in the plan's run directory"
    tags = {"images": set(), "scalars": set()}
    for ev in events:
        acc = EventAccumulator(str(ev), size_guidance={"images": 0, "scalars": 0})
        acc.Reload()
        tags["images"] |= set(acc.Tags()["images"])
        tags["scalars"] |= set(acc.Tags()["scalars"])
    assert "plan/paper_task1" in tags["images"]
    assert "plan/score" in tags["scalars"]
