"""Planning quality as a metric: what a planner does with each model, judged by a common model.

Perplexity says how well a model predicts held-out motion; a user choosing a model for the
planner wants to know what the plans look like. :func:`planning_quality`:

1. splits the corpus into cross-validation folds and takes fold 0: every model is fitted on its
   training motions, the *judge* is independent of them: ``judge="heldout_ngram"`` (default) is an
   n-gram (``judge_order``, Witten-Bell) fitted on fold 0's held-out motions, with the whole
   corpus's vocabulary (so every pose of a plan has a probability); ``judge="mixture"`` is the
   EM mixture of the best n-gram and the LSTM fitted on the training motions;
2. plans a fixed, seeded suite of tasks (:func:`planning_suite`: the paper's three tasks and
   ``n_random`` random tasks of 4-12 m with 0-3 support windows per hand, each feasible under
   the relaxation of the planner: a chain of known transitions covers it) with each model: the
   finite-state n-grams by exact A*, the others by the beam (their states cannot be enumerated
   for A*'s bound), every plan checked by :func:`motionlm.planning.validate`;
3. reports per model (``planning_quality.csv``, columns :data:`PLANNING_COLUMNS`): ``tasks``,
   ``success_rate`` (valid plans found / tasks), ``judge_log10_prob_mean`` (the judge's log10
   P(plan </s>), mean over the model's successful plans), ``hand_support_share`` (poses using a
   hand / poses), ``overshoot_m_mean`` (distance covered - task distance), ``iterations_median``
   (the planner's search iterations).

The translation model is the corpus's (the geometry of the transitions, not a language model),
the same for every model.
"""

from __future__ import annotations

import math
import os
import statistics
import time
from pathlib import Path
from typing import Callable, Mapping, Sequence

import numpy as np
import pandas as pd

from motionlm.corpus import PoseCorpus
from motionlm.errors import ConfigError, MotionLMError, NoPlanFound
from motionlm.lm.scoring import Scorer, sequence_log10_prob
from motionlm.planning.search import Problem, diagnose, plan as run_planner
from motionlm.planning.task import ContactWindow, Task, paper_task, token_mask
from motionlm.planning.translation import TranslationModel
from motionlm.planning.validate import validate
from motionlm.study.options import JUDGES, PlanningQualitySettings

PLANNING_COLUMNS = ["model", "tasks", "success_rate", "judge_log10_prob_mean", "hand_support_share",
                    "overshoot_m_mean", "iterations_median"]


def random_task(rng: np.random.Generator, name: str) -> Task:
    """A walk of 4-12 m (0.1 m steps) with 0-3 non-overlapping support windows of 1-2.5 m per hand."""
    distance = round(float(rng.uniform(4.0, 12.0)), 1)
    windows = []
    for limb in ("LH", "RH"):
        placed: list[tuple[float, float]] = []
        for _ in range(int(rng.integers(0, 4))):
            for _try in range(20):
                length = round(float(rng.uniform(1.0, 2.5)), 1)
                start = round(float(rng.uniform(0.5, max(0.5, distance - 0.5 - length))), 1)
                end = min(round(start + length, 1), distance)
                if all(end < a - 0.3 or start > b + 0.3 for a, b in placed):
                    placed.append((start, end))
                    break
        windows += [ContactWindow(limb, a, b) for a, b in sorted(placed)]
    return Task(name=name, distance_m=distance, windows=tuple(windows), start_token="neutral", end_token="neutral")


def planning_suite(scorer: Scorer, translation: TranslationModel, representatives: Mapping, *, n_random: int = 12,
                   seed: int = 0, max_draws: int = 1000) -> list[Task]:
    """The paper's three tasks and ``n_random`` random feasible tasks (``numpy.random.default_rng(seed)``;
    a drawn task the relaxation proves infeasible for ``scorer``'s vocabulary is drawn again)."""
    tasks = [paper_task(k, representatives=representatives) for k in (1, 2, 3)]
    rng = np.random.default_rng(seed)
    draws = 0
    while len(tasks) < 3 + n_random:
        draws += 1
        if draws > max_draws:
            raise ConfigError(f"planning suite: {max_draws} random tasks drawn, only {len(tasks) - 3} feasible; "
                              "the corpus knows too few transitions for hand-supported walks")
        task = random_task(rng, f"random{len(tasks) - 2:02d}").resolve_neutral(representatives)
        try:
            diagnose(Problem(task, scorer, translation), None)
        except NoPlanFound:
            continue
        tasks.append(task)
    return tasks


def _finite_state(cfg: Mapping) -> bool:
    return str(cfg.get("kind")) == "ngram"


def plan_suite(label: str, scorer: Scorer, cfg: Mapping, tasks: Sequence[Task], translation: TranslationModel,
               judge: Scorer, settings: PlanningQualitySettings) -> list[dict]:
    """One row per task: the plan of ``scorer`` (A* for an n-gram, else the beam), validated and judged."""
    rows = []
    for task in tasks:
        t0 = time.perf_counter()
        row = {"model": label, "task": task.name, "distance_m": task.distance_m, "status": "ok", "reason": None}
        try:
            if _finite_state(cfg):
                p = run_planner(task, scorer, translation, strategy="astar", time_limit_s=settings.time_limit_s)
            else:
                p = run_planner(task, scorer, translation, strategy="beam", width=settings.beam_width,
                                time_limit_s=settings.time_limit_s)
            errs = validate(p, task, translation=translation, scorer=scorer, tol=1e-4)
            if errs:
                row.update(status="invalid", reason="; ".join(errs[:3]))
            else:
                hands = sum(1 for t in p.tokens if token_mask(t) & 0b1100)
                row.update(judge_log10_prob=sequence_log10_prob(judge, p.tokens), n_poses=len(p.tokens),
                           hand_poses=hands, overshoot_m=p.distance_m - task.distance_m,
                           iterations=p.stats.iterations, log10_prob=p.log10_prob, penalty=p.penalty,
                           tokens=" ".join(p.tokens))
        except NoPlanFound as exc:
            row.update(status="failed", reason=exc.reason)
        except MotionLMError as exc:
            row.update(status="failed", reason=f"{type(exc).__name__}: {exc}")
        row["time_s"] = time.perf_counter() - t0
        rows.append(row)
    return rows


def _lean(scorer: Scorer) -> Scorer:
    """The scorer with its state caches emptied (a neural scorer may hold hundreds of MB of them),
    before it is sent to a worker process; the scores do not depend on the cache."""
    for s in [scorer, *getattr(scorer, "components", ())]:
        clear = getattr(s, "clear_cache", None)
        if clear is not None:
            clear()
    return scorer


def summarise(plans: pd.DataFrame) -> pd.DataFrame:
    """planning_quality.csv from the per-plan rows of :func:`plan_suite`."""
    out = []
    for label, g in plans.groupby("model", sort=False):
        ok = g[g["status"] == "ok"]
        poses = float(ok["n_poses"].sum()) if not ok.empty else 0.0
        out.append({
            "model": label, "tasks": int(len(g)), "success_rate": float(len(ok) / len(g)) if len(g) else math.nan,
            "judge_log10_prob_mean": float(ok["judge_log10_prob"].mean()) if not ok.empty else math.nan,
            "hand_support_share": float(ok["hand_poses"].sum() / poses) if poses else math.nan,
            "overshoot_m_mean": float(ok["overshoot_m"].mean()) if not ok.empty else math.nan,
            "iterations_median": float(statistics.median(ok["iterations"])) if not ok.empty else math.nan,
        })
    return pd.DataFrame(out, columns=PLANNING_COLUMNS)


def fold0_models(corpus: PoseCorpus, models: Mapping[str, Mapping], *, n_folds: int = 5, seed: int = 0,
                 fit: Callable | None = None, progress: Callable[[str], None] | None = None) -> dict[str, Scorer]:
    """Every model (label -> model config) fitted on fold 0's training motions (what the planning
    suite plans with and the reproduce job samples from; fold 0's test motions stay held out)."""
    from motionlm.lm.factory import fit_scorer

    fit = fit or fit_scorer
    fold = corpus.folds(n_folds)[0]
    sents = corpus.token_lists()
    train = [sents[i] for i in fold.train]
    out = {}
    for label, cfg in models.items():
        if progress:
            progress(f"fitting {label} on {len(train)} motions (fold 0's training part)")
        out[label] = fit(dict(cfg), train, seed=seed, run_dir=None)
    return out


def planning_quality(corpus: PoseCorpus, catalogue, models: Mapping[str, Mapping], out_dir: str | Path, *,
                     settings: PlanningQualitySettings = PlanningQualitySettings(), fit: Callable | None = None,
                     judge_mixture: Mapping | None = None, progress: Callable[[str], None] | None = None,
                     fitted: Mapping[str, Scorer] | None = None) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Fit every model (label -> model config) on fold 0's training motions, plan the suite with
    each, judge the plans; write planning_quality.csv and planning_plans.csv into ``out_dir``.
    planning_tasks.csv lists the suite. Returns (the summary, with ``attrs["judge"]`` naming the
    judge; the per-plan rows)."""
    from motionlm._io import atomic_write_text
    from motionlm.lm.factory import fit_scorer
    from motionlm.planning.translation import fit_translation

    if not models:
        raise ConfigError("planning quality: no model to plan with")
    reps = getattr(catalogue, "representatives_", None)
    if reps is None:
        raise ConfigError("planning quality needs the corpus's shape-pose catalogue (its representatives give "
                          "the neutral start pose); use corpus.source default, synthetic or prepare")
    fit = fit or fit_scorer
    fold = corpus.folds(settings.n_folds)[0]
    sents = corpus.token_lists()
    train = [sents[i] for i in fold.train]
    heldout = [sents[i] for i in fold.test]
    if fitted is None:
        fitted = fold0_models(corpus, models, n_folds=settings.n_folds, seed=settings.seed, fit=fit, progress=progress)
    if settings.judge == "heldout_ngram":
        from motionlm.lm.ngram import estimate

        judge = estimate(heldout, order=settings.judge_order, smoothing="wb",
                         vocab=sorted({t for s in sents for t in s}))
        judge_text = (f"a {settings.judge_order}-gram Witten-Bell model fitted on fold 0's {len(heldout)} held-out "
                      "motions (the corpus's vocabulary)")
    else:
        if judge_mixture is None:
            raise ConfigError("planning.judge=mixture needs a mixture configuration (the reproduce job and compare.py "
                              "build it from the best n-gram and the LSTM)")
        judge = fit(dict(judge_mixture), train, seed=settings.seed, run_dir=None)
        judge_text = "the EM mixture of the best n-gram and the LSTM fitted on fold 0's training motions"
    translation = fit_translation(corpus, None, representatives=reps)
    first = next(iter(fitted.values()))
    tasks = planning_suite(first, translation, reps, n_random=settings.n_random, seed=settings.seed)
    rows = []
    workers = min(settings.workers, len(fitted), os.cpu_count() or 1)
    if workers > 1:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        if progress:
            progress(f"planning quality: {len(fitted)} models x {len(tasks)} tasks in {workers} processes")
        with ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn")) as pool:
            futures = [pool.submit(plan_suite, label, _lean(scorer), models[label], tasks, translation, judge, settings)
                       for label, scorer in fitted.items()]
            for fut in futures:  # in the models' order: the table does not depend on which finished first
                rows += fut.result()
    else:
        for label, scorer in fitted.items():
            if progress:
                progress(f"planning quality: {label}: {len(tasks)} tasks")
            rows += plan_suite(label, scorer, models[label], tasks, translation, judge, settings)
    plans = pd.DataFrame(rows)
    table = summarise(plans)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "planning_quality.csv", table.to_csv(index=False))
    atomic_write_text(out / "planning_plans.csv", plans.to_csv(index=False))
    atomic_write_text(out / "planning_tasks.csv", pd.DataFrame([{
        "task": t.name, "distance_m": t.distance_m,
        "windows": "; ".join(f"{w.limb} {w.start_m:g}-{w.end_m:g} m" for w in t.windows) or "none",
    } for t in tasks]).to_csv(index=False))
    table.attrs["judge"] = judge_text
    return table, plans


__all__ = ["PlanningQualitySettings", "PLANNING_COLUMNS", "fold0_models", "planning_suite", "random_task", "plan_suite",
           "summarise", "planning_quality"]
