"""The project's main job as a plain function: corpus -> Table I -> Table II sweep -> best model ->
plans (Table III, Fig. 5) -> LSTM and Transformer CV -> neural-vs-n-gram table -> learning curve
-> ``report.md``.

Every stage writes into the run directory (layout below) and the report gathers them, with the
paper's values beside ours where the paper has them. Every number comes from this run; rerunning
with the same configuration reproduces every number (timings aside).

    <run>/corpus.json, corpus.txt       the corpus (PoseCorpus JSON, SRILM text)
    <run>/sweep/<job>/metrics.json      Table II jobs (the same job as experiments/sweep.py)
    <run>/compare/                      table2.{md,csv,tex}, table2_heatmap.png, runs.csv
    <run>/best.arpa                     the best n-gram model, trained on the whole corpus
    <run>/plans/task<k>.{json,md}, task<k>_poses.png, task<k>_contacts.png   plans (Table III, Fig. 5)
    <run>/neural/<kind>/seed<k>/metrics.json   neural CV jobs, one per seed (neural.seeds)
    <run>/compare/significance.{csv,md} paired significance of every model pair
    <run>/learning_curve/n=<N>/<model>/ learning-curve jobs; learning_curve.{csv,png}
    <run>/tb/                           TensorBoard: the plans as figures
    <run>/report.md, metrics.json
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Mapping

import pandas as pd

from motionlm._io import atomic_write_json, provenance
from motionlm.corpus import PoseCorpus
from motionlm.errors import ConfigError, MotionLMError
from motionlm.paper import PAPER_ITERATIONS, PAPER_PLAN_DISTANCE_M
from motionlm.pipeline.jobs import corpus_cache_dir
from motionlm.prepare import table1, table1_markdown
from motionlm.study.compare import PAPER_TABLE2, best_ngram, frame_to_markdown, model_table, scan_runs, write_comparison
from motionlm.study.data import CorpusSpec, cached_corpus_and_catalogue, synthetic_corpus
from motionlm.study.jobs import CVSettings, JobSpec, grid, job_dirname, run_jobs, run_sweep
from motionlm.study.learning_curve import curve_table, run_learning_curve, verdict
from motionlm.study.report import Report
from motionlm.viz.tensorboard import log_png

STAGES = ("table1", "table2", "plans", "neural", "sampling", "planning", "learning_curve")


class Progress:
    """Prints ``[mm:ss] message`` lines (flushed), the progress a long job shows."""

    def __init__(self, echo: Callable[[str], None] | None = None) -> None:
        self.start = time.perf_counter()
        self.echo = echo or (lambda s: print(s, flush=True))

    def __call__(self, message: str) -> None:
        t = time.perf_counter() - self.start
        self.echo(f"[{int(t // 60):02d}:{t % 60:04.1f}] {message}")

    @property
    def elapsed_s(self) -> float:
        return time.perf_counter() - self.start


@dataclass
class ReproduceResult:
    run_dir: Path
    report_path: Path
    metrics: dict = field(default_factory=dict)


def _models(cfg: Mapping) -> dict[str, dict]:
    models = dict(cfg.get("models") or {})
    if "ngram" not in models:
        raise ConfigError("reproduce: models.ngram is missing (conf/reproduce.yaml's defaults put conf/model/ngram.yaml there)")
    return {k: dict(v) for k, v in models.items() if v}


def _neural_cfg(base: Mapping, overrides: Mapping | None) -> dict:
    return {**dict(base), **dict(overrides or {})}


def run_reproduce(cfg: Mapping, run_dir: str | Path, *, fit: Callable | None = None,
                  corpus: PoseCorpus | None = None, catalogue: object | None = None,
                  corpus_for_size: Callable[[int], PoseCorpus] | None = None,
                  progress: Callable[[str], None] | None = None) -> ReproduceResult:
    """Run the stages ``cfg['stages']`` into ``run_dir`` and write ``report.md``.

    cfg: the resolved conf/reproduce.yaml as a dict. ``corpus``/``catalogue`` override the corpus
    the config names, ``corpus_for_size(n)`` the learning curve's generator, ``fit`` the model
    factory's ``fit_scorer`` (tests use all three to run a miniature).
    """
    run = Path(run_dir)
    run.mkdir(parents=True, exist_ok=True)
    say = progress or Progress()
    stages = list(cfg.get("stages") or STAGES)
    unknown = sorted(set(stages) - set(STAGES))
    if unknown:
        raise ConfigError(f"reproduce.stages: unknown stage(s) {unknown}; known: {list(STAGES)}")
    seed = int(cfg.get("seed", 0))
    cv_cfg = dict(cfg.get("cv") or {})
    cv = CVSettings(n_folds=int(cv_cfg.get("n_folds", 5)), fold_seed=cv_cfg.get("fold_seed"), seed=seed)
    models = _models(cfg)
    tb = bool(cfg.get("tensorboard", True))
    rep = Report(run / "report.md", "motionlm: reproducing Mandery et al. (IROS 2016) on synthetic data")
    summary: dict = {"kind": "reproduce", "status": "ok", "stages": stages}
    t0 = time.perf_counter()

    # ---- corpus ------------------------------------------------------------------------------
    spec = CorpusSpec.from_mapping(cfg.get("corpus") or {"source": "default", "seed": seed})
    if corpus is None:
        say(f"corpus: loading ({spec.source}, seed {spec.seed})")
        # a generated corpus is kept in paths.cache_dir by the hash of its config and the code
        # (regenerating the default one takes ~10 s); other sources read their files
        corpus, catalogue = cached_corpus_and_catalogue(spec, corpus_cache_dir(cfg))
    corpus.to_json(run / "corpus.json")
    corpus.to_srilm_text(run / "corpus.txt")
    say(f"corpus: {len(corpus)} motions, {corpus.n_tokens} tokens, {len(corpus.vocabulary())} shape poses")
    rep.text(f"Run directory: `{run}`. Seed {seed}. Corpus: {spec.source} ({len(corpus)} motions, "
             f"{corpus.n_tokens} pose tokens, {len(corpus.vocabulary())} distinct shape poses). "
             f"Cross-validation: {cv.n_folds}-fold by motion "
             f"({'motion i in fold i % k' if cv.fold_seed is None else f'shuffled with seed {cv.fold_seed}'}).")
    summary["corpus"] = {"n_motions": len(corpus), "n_tokens": corpus.n_tokens, "vocabulary": len(corpus.vocabulary())}

    # ---- Table I -----------------------------------------------------------------------------
    if "table1" in stages:
        stats = table1(corpus)
        stats.to_csv(run / "table1.csv", index=False)
        rep.heading("Table I: support poses and shape poses").text(
            "Occurrences of each support pose and number of distinct shape poses in our corpus, with the "
            "paper's values (KIT whole-body database, 2813 support-pose occurrences) beside them.\n\n"
            + table1_markdown(stats))
        say("Table I written")

    # ---- Table II ----------------------------------------------------------------------------
    best_cfg: dict | None = None
    df_sweep = None
    t2 = dict(cfg.get("table2") or {})
    if "table2" in stages or "plans" in stages or "neural" in stages or "learning_curve" in stages:
        orders = list(t2.get("orders", [2, 3, 4, 5, 6]))
        smoothings = list(t2.get("smoothing", ["gt", "kn", "wb"]))
        axes = {"order": orders, "smoothing": smoothings}
        for extra in ("interpolate", "cutoffs"):
            if t2.get(extra) is not None:
                axes[extra] = list(t2[extra]) if isinstance(t2[extra], (list, tuple)) else [t2[extra]]
        cfgs = grid(models["ngram"], **axes)
        say(f"Table II: {len(cfgs)} n-gram configurations x {cv.n_folds} folds")
        run_sweep(corpus, cfgs, root_dir=run / "sweep", cv=cv, corpus_spec=spec.to_dict(), fit=fit,
                  tensorboard=tb, progress=say)
        df_sweep = scan_runs([run / "sweep"])
        out = write_comparison(df_sweep, run / "compare", value=str(t2.get("value", "pooled_ppl")), seed=seed)
        tab = out.table
        best = best_ngram(df_sweep, value=str(t2.get("value", "pooled_ppl")))
        if best is None:
            raise ConfigError("Table II: every n-gram configuration failed; see the errors in "
                              f"{run / 'compare' / 'table2.md'}")
        best_cfg = {**models["ngram"], "order": int(best["order"]), "smoothing": str(best["smoothing"]),
                    "interpolate": bool(best["interpolate"]), "cutoffs": best["cutoffs"]}
        summary["table2"] = {"best": best["label"], "best_pooled_ppl": float(best["pooled_ppl"]),
                             "n_failed": tab.n_failed if tab else 0,
                             "cells": {f"{o}/{c}": (None if math.isnan(v) else float(v))
                                       for (o, c), v in tab.values.stack(future_stack=True).items()}}
        if "table2" in stages:
            rep.heading("Table II: n-gram perplexities, 5-fold cross-validation").text(
                f"Pooled perplexity over all {cv.n_folds} test folds (the paper's \"combined perplexities\"), "
                "± the standard deviation of the per-fold perplexities; the best in bold where it is significantly "
                "better than the second best (paired by sentence, `compare/significance.csv`); the paper's value in "
                "parentheses; `failed` = the model could not be estimated (SRILM's reason below). The paper's "
                "best is the 5-gram Witten-Bell model (3.7493).\n\n" + tab.to_markdown(paper=PAPER_TABLE2)
                + f"\nBest here: {best['label']}, pooled ppl {best['pooled_ppl']:.4f}. "
                + (out.verdicts.get("table2") or ""))
            rep.figure(out.files["table2_png"], "Table II as a heat map (hatched: failed)")
        say(f"Table II: best {best['label']} (pooled ppl {best['pooled_ppl']:.4f})")

    # ---- plans -------------------------------------------------------------------------------
    if "plans" in stages:
        _plans_stage(cfg, run, corpus, catalogue, best_cfg, fit, rep, summary, say, tb, spec)

    # ---- neural ------------------------------------------------------------------------------
    neural_names = [k for k in models if k != "ngram"]
    neural = dict(cfg.get("neural") or {})
    # every neural model of this run keeps its trained weights in train_cache/ by fingerprint: the
    # mixture's full-fold LSTM is the LSTM job's fold model, fold 0's refits are the jobs' fold 0
    neural["overrides"] = {**dict(neural.get("overrides") or {}), "cache_dir": str(run / "train_cache")}
    if "neural" in stages:
        if not neural_names:
            rep.missing("LSTM and Transformer cross-validation", "conf/model/lstm.yaml and transformer.yaml "
                        "are absent (the neural models are not installed)")
        n_seeds = int(neural.get("seeds", 3))
        specs = []
        for name in neural_names:
            mcfg = _neural_cfg(models[name], neural.get("overrides"))
            say(f"neural: {name} {cv.n_folds}-fold CV x {n_seeds} seeds ({_brief(mcfg)})")
            specs += _seed_specs(corpus, mcfg, run / "neural" / name, cv, n_seeds, spec.to_dict(), tb)
        if neural.get("mixture", True) and "lstm" in models:
            # the EM mixture of the best n-gram and the LSTM (weights on held-out training text)
            mcfg = {"kind": "mixture", "weights": "em", "heldout_every": int(neural.get("mixture_heldout_every", 5)),
                    "components": {"ngram": dict(best_cfg or models["ngram"]),
                                   "lstm": _neural_cfg(models["lstm"], neural.get("overrides"))}}
            say(f"neural: n-gram + LSTM mixture {cv.n_folds}-fold CV x {n_seeds} seeds (EM weights on every "
                f"{mcfg['heldout_every']}th training motion)")
            specs += _seed_specs(corpus, mcfg, run / "neural" / "mixture", cv, n_seeds, spec.to_dict(), tb)
        # the LSTM jobs first, then the mixture (whose full-fold LSTMs are theirs, from the cache),
        # then the rest
        rank = {"lstm": 0, "mixture": 1}
        specs.sort(key=lambda j: rank.get(str(j.model_cfg.get("kind")), 2))
        workers = int(neural.get("workers", 2))
        say(f"neural: {len(specs)} jobs in {min(workers, len(specs))} process(es)")
        run_jobs(specs, workers=workers, fit=fit, progress=lambda m: say(f"neural: {m}"))
        dfm = scan_runs([p for p in (run / "sweep", run / "neural") if p.exists()])
        cmp = write_comparison(dfm, run / "compare", value=str(t2.get("value", "pooled_ppl")), seed=seed)
        table = cmp.models
        table.drop(columns=["run_dirs"]).to_csv(run / "neural_vs_ngram.csv", index=False)
        summary["neural_vs_ngram"] = {r["model"]: (None if math.isnan(r["pooled_ppl"]) else float(r["pooled_ppl"]))
                                      for _, r in table.iterrows()}
        summary["neural_vs_ngram_seed_sd"] = {r["model"]: (None if math.isnan(r["seed_sd"]) else float(r["seed_sd"]))
                                              for _, r in table.iterrows()}
        summary["significance"] = {"file": "compare/significance.csv", "verdict": cmp.verdicts.get("models"),
                                   "table2_verdict": cmp.verdicts.get("table2")}
        sig_rows = cmp.significance
        shown_pairs = set(table["model"])
        sig_models = sig_rows[sig_rows["model_a"].isin(shown_pairs) & sig_rows["model_b"].isin(shown_pairs)]
        from motionlm.study.compare import models_markdown, significance_markdown

        rep.heading("Neural vs n-gram").text(
            "The best n-gram configuration of Table II against the LSTM and the Transformer, and their linear "
            "mixture (the best n-gram with the LSTM, weights fitted by EM on every 5th training motion with the "
            "components refitted without it, never on the test fold), on the same folds "
            "and with the same perplexity function (SRILM's rules: `</s>` counted, OOVs excluded). Models that "
            f"draw random numbers are trained with {n_seeds} seeds: their pooled perplexity is the mean ± the "
            "standard deviation over the seeds. The best model is bold only where its lead over the runner-up "
            "is significant (below). Neural "
            f"settings in this run: {_brief(neural.get('overrides') or {})} (see conf/reproduce.yaml: "
            "the models' own sizes and epochs, with early stopping). The paper has no neural models.\n\n"
            + models_markdown(table) + (f"\n{cmp.verdicts['models']}\n" if cmp.verdicts.get("models") else ""))
        rep.heading("Are the differences significant?", 3).text(
            "Paired by test sentence over the same folds (`compare/significance.csv`; every pair of the table "
            "above, and every n-gram configuration of Table II against the best one in the same file):\n\n"
            + significance_markdown(sig_models))

    # ---- sampling and planning quality (fold 0's models) -------------------------------------
    if "sampling" in stages or "planning" in stages:
        _fold0_stages(cfg, run, corpus, catalogue, best_cfg, models, neural, fit, rep, summary, say, stages)

    # ---- learning curve ----------------------------------------------------------------------
    if "learning_curve" in stages:
        _learning_curve_stage(cfg, run, corpus, spec, best_cfg, models, neural, fit, rep, summary, say, tb,
                              corpus_for_size)

    summary["elapsed_s"] = round(time.perf_counter() - t0, 1)
    rep.heading("How this report was made").text(
        f"`python experiments/reproduce.py` (conf/reproduce.yaml), stages {stages}, in {summary['elapsed_s']} s. "
        "Provenance (package version, git commit, seed) is in metrics.json; the resolved configuration in "
        "config.yaml. `tensorboard --logdir " + str(run) + "` shows every job's hyperparameters and metrics.")
    report_path = rep.write()
    metrics = {**summary, "config": dict(cfg), "provenance": provenance(seed)}
    atomic_write_json(run / "metrics.json", metrics)
    say(f"report written: {report_path}")
    return ReproduceResult(run_dir=run, report_path=report_path, metrics=metrics)


def _seed_specs(corpus, mcfg, base_dir: Path, cv: CVSettings, n_seeds: int, spec: Mapping, tb: bool) -> list[JobSpec]:
    """The jobs of one model over ``n_seeds`` seeds: ``<base_dir>/seed<k>/``, model seed cv.seed + k."""
    if n_seeds < 1:
        raise ConfigError(f"neural.seeds must be >= 1, got {n_seeds}")
    return [JobSpec(corpus=corpus, model_cfg=dict(mcfg), run_dir=base_dir / f"seed{k}",
                    cv=dataclasses.replace(cv, seed=cv.seed + k), corpus_spec=spec, tensorboard=tb)
            for k in range(n_seeds)]


def _fold0_stages(cfg, run, corpus, catalogue, best_cfg, models, neural, fit, rep, summary, say, stages) -> None:
    """Sampling (samples of each model vs fold 0's held-out motions) and planning quality (the task
    suite planned with each model, judged), both with the models fitted on fold 0's training part."""
    from motionlm._config import build
    from motionlm.pipeline.sample import sample_models
    from motionlm.study.compare import frame_to_markdown
    from motionlm.study.options import PlanningQualitySettings
    from motionlm.study.planning_quality import fold0_models, planning_quality

    if best_cfg is None:
        raise ConfigError("reproduce: the sampling and planning stages need the table2 stage (the best n-gram)")
    seed = int(cfg.get("seed", 0))
    cv_cfg = dict(cfg.get("cv") or {})
    n_folds = int(cv_cfg.get("n_folds", 5))
    label = f"{best_cfg['order']}-gram {best_cfg['smoothing']}"
    cfgs = {label: dict(best_cfg)}
    for name in models:
        if name != "ngram":
            cfgs[name] = _neural_cfg(models[name], neural.get("overrides"))
    mixture = None
    if neural.get("mixture", True) and "lstm" in cfgs:
        mixture = {"kind": "mixture", "weights": "em", "heldout_every": int(neural.get("mixture_heldout_every", 5)),
                   "components": {"ngram": dict(best_cfg), "lstm": cfgs["lstm"]}}
        cfgs["mixture"] = mixture
    fitted = fold0_models(corpus, cfgs, n_folds=n_folds, seed=seed, fit=fit, progress=say)
    fold = corpus.folds(n_folds)[0]
    sents = corpus.token_lists()
    train, heldout = [sents[i] for i in fold.train], [sents[i] for i in fold.test]
    if "sampling" in stages:
        sc = dict(cfg.get("sampling") or {})
        n = int(sc.get("n", 1000))
        say(f"sampling: {n} sentences from each of {len(fitted)} models")
        table = sample_models(fitted, heldout, train, run / "sampling", n=n, seed=seed,
                              temperature=float(sc.get("temperature", 1.0)), max_length=int(sc.get("max_length", 200)),
                              reference_label=f"held-out fold 0 ({len(heldout)} motions)")
        summary["sampling"] = json.loads(table.to_json(orient="records"))
        rep.heading("Sampling: do the models' sentences look like real motion?").text(
            f"{n} sentences sampled from each model fitted on fold 0's {len(train)} training motions (temperature "
            f"{float(sc.get('temperature', 1.0)):g}, seed {seed}), against fold 0's {len(heldout)} held-out motions. "
            "JS: Jensen-Shannon divergence (bits) of the support-pose and shape-pose distributions; unseen: "
            "transitions the training motions never show; impossible: a hand released while a hand grasps in one "
            "step, both feet lifted at once, a support pose never seen, or no support.\n\n"
            + (run / "sampling" / "sampling.md").read_text(encoding="utf-8"))
        rep.figure(run / "sampling" / "sampling.png", "Sampled vs held-out sentences: support poses and lengths")
    if "planning" in stages:
        st = build(PlanningQualitySettings, {**dict(cfg.get("planning") or {}), "n_folds": n_folds}, where="planning")
        say(f"planning quality: 3 paper tasks + {st.n_random} random tasks with each of {len(fitted)} models")
        table, _plans = planning_quality(corpus, catalogue, cfgs, run / "planning", settings=st, fit=fit,
                                         judge_mixture=mixture, fitted=fitted, progress=say)
        summary["planning_quality"] = json.loads(table.to_json(orient="records"))
        ppl = summary.get("neural_vs_ngram") or {}
        def pooled(m: str) -> float:
            if m == label:
                return (summary.get("table2") or {}).get("best_pooled_ppl", math.nan)
            hit = [v for k, v in ppl.items() if k == m or (m == "mixture" and k.startswith("mixture"))]
            return hit[0] if hit and hit[0] is not None else math.nan

        shown = table.assign(pooled_ppl=[pooled(m) for m in table["model"]])
        rep.heading("Planning quality: does lower perplexity mean better plans?").text(
            f"The paper's three tasks and {st.n_random} random feasible tasks (4-12 m, 0-3 support windows per hand, "
            f"seed {st.seed}; `planning/planning_tasks.csv`) planned with each model fitted on fold 0's training "
            "motions (n-grams: exact A*; the others: beam, width "
            f"{st.beam_width}); every plan validated. Judge: {table.attrs['judge']}; its log10 P(plan) is comparable "
            "across models. Beside it the pooled CV perplexity of the same configuration (5 folds).\n\n"
            + frame_to_markdown(shown, columns=["model", "pooled_ppl", "tasks", "success_rate", "judge_log10_prob_mean",
                                                "hand_support_share", "overshoot_m_mean", "iterations_median"]))


def _brief(cfg: Mapping) -> str:
    keys = ("kind", "d_model", "n_layers", "epochs", "batch_size", "patience")
    return ", ".join(f"{k}={cfg[k]}" for k in keys if k in cfg) or "defaults"


def _plans_stage(cfg, run, corpus, catalogue, best_cfg, fit, rep, summary, say, tb, spec) -> None:
    """The paper's tasks planned with the best model, each by the plan app's own function
    (:func:`motionlm.pipeline.plan.run_plan`: plans/task<k>/ holds plan.md, plan.json, plan.png,
    metrics.json as a plan run does), plus the contact chart of Fig. 5."""
    from motionlm.pipeline.jobs import fit_full_model
    from motionlm.pipeline.plan import run_plan
    from motionlm.planning.options import planner_options
    from motionlm.planning.plan import Plan
    from motionlm.planning.task import paper_task
    from motionlm.planning.translation import fit_translation

    rep.heading("Plans for the paper's three tasks (Table III, Fig. 5)")

    if best_cfg is None:
        raise ConfigError("reproduce: the plans stage needs the table2 stage (the best model)")
    pcfg = dict(cfg.get("plans") or {})
    planner = dict(cfg.get("planner") or {"strategy": "astar"})  # conf/planner/<strategy>.yaml
    strategy, options = planner_options(planner)
    seed = int(cfg.get("seed", 0))
    say(f"plans: training {best_cfg['order']}-gram {best_cfg['smoothing']} on all {len(corpus)} motions")
    # saved in <run>/model/ (model.arpa, model.json): plan.py model.from_run=<run> plans with it
    lm, desc = fit_full_model(corpus, best_cfg, run, spec=spec, seed=seed, fit=fit)
    reps = getattr(catalogue, "representatives_", None)
    skeletons = getattr(catalogue, "skeletons_", None)
    translation = fit_translation(corpus, pcfg.get("translation"), representatives=reps)
    plans_dir = run / "plans"
    plans_dir.mkdir(exist_ok=True)
    summary["plans"] = {}
    rep.text(f"Model: the best Table II configuration ({best_cfg['order']}-gram {best_cfg['smoothing']}) trained on "
             f"the whole corpus (saved in `model/`); search: `{strategy}` ({_brief_options(options)}). The paper "
             "(5-gram Witten-Bell, KIT data) needs 5171, 7046 and 14052 iterations and covers 6.0 m, 8.06 m and 6.34 m.")
    writer = _tb_writer(run / "tb") if tb else None
    used = {"source": "fitted", **desc, "config": dict(best_cfg)}
    for k in list(pcfg.get("tasks", [1, 2, 3])):
        task = paper_task(int(k), representatives=reps)  # the neutral double-foot pose, as experiments/plan.py
        say(f"plans: task {k} ({task.distance_m:g} m, {strategy})")
        task_dir = plans_dir / f"task{k}"
        try:
            m = run_plan(task=task, scorer=lm, translation=translation, planner_cfg=planner, run_dir=task_dir,
                         model_kind=str(best_cfg.get("kind", "ngram")), seed=seed, representatives=reps,
                         skeletons=skeletons, tensorboard=False, model=used)
        except MotionLMError as exc:  # a task the model cannot plan at all (an unknown start pose, ...)
            m = {"status": "failed", "reason": "error", "error": f"{type(exc).__name__}: {exc}"}
        if m["status"] != "ok":
            summary["plans"][f"task{k}"] = {"status": "failed", "reason": m.get("reason"), "error": m.get("error")}
            rep.heading(f"Task {k}", 3).text(f"**No plan found** ({m.get('reason')}): {m.get('error')}")
            say(f"plans: task {k} FAILED: {m.get('error')}")
            continue
        p = Plan.read_json(task_dir / "plan.json")
        md = p.to_markdown()
        st = m["plan"]["stats"]
        summary["plans"][f"task{k}"] = {"status": "ok", "tokens": list(p.tokens), "distance_m": p.distance_m,
                                        "log10_prob": p.log10_prob, "penalty": p.penalty,
                                        "iterations": st["iterations"], "valid": m["plan"]["valid"]}
        title = "Table III: plan of task 1" if int(k) == 1 else f"Plan of task {k}"
        rep.heading(title, 3).text(
            f"{len(p.tokens)} poses, {p.distance_m:.2f} m (paper {PAPER_PLAN_DISTANCE_M.get(int(k), '–')} m), "
            f"{st['iterations']} iterations (paper {PAPER_ITERATIONS.get(int(k), '–')}).\n\n" + md)
        for fig_path, caption in _plan_figures(p, task, task_dir, k):
            rep.figure(fig_path, caption)
            if writer is not None:
                log_png(writer, f"plans/task{k}/{fig_path.stem}", fig_path)
        say(f"plans: task {k}: {len(p.tokens)} poses, {p.distance_m:.2f} m, {st['iterations']} iterations")
    if writer is not None:
        writer.close()


def _brief_options(options: Mapping) -> str:
    return ", ".join(f"{k}={v}" for k, v in options.items()) or "defaults"


def _tb_writer(log_dir: Path):
    from torch.utils.tensorboard import SummaryWriter

    return SummaryWriter(log_dir=str(log_dir))


def _plan_figures(p, task, task_dir: Path, k) -> list[tuple[Path, str]]:
    """Fig. 5 for one task: the plan figure run_plan drew (plan.png: the shape poses at their CoM
    distance) and the contact chart (motionlm.viz.tables: which limb supports where)."""
    from motionlm.viz.tables import plan_strip

    contacts = plan_strip(p, task, task_dir / "contacts.png")
    return [(task_dir / "plan.png", f"Fig. 5, task {k}: the planned shape poses at their CoM distance (support limbs red)"),
            (contacts, f"Fig. 5, task {k}: support contacts along the walk (shaded: allowed hand contacts)")]


def _learning_curve_stage(cfg, run, corpus, spec, best_cfg, models, neural, fit, rep, summary, say, tb,
                          generator=None) -> None:
    from motionlm.study.learning_curve import nested_subset

    lc = dict(cfg.get("learning_curve") or {})
    sizes = [int(s) for s in lc.get("sizes", [140, 280])]
    if best_cfg is None:
        raise ConfigError("reproduce: the learning_curve stage needs the table2 stage (the best n-gram)")
    label = f"{best_cfg['order']}-gram {best_cfg['smoothing']}"
    curve_models = {label: best_cfg}
    for name in models:
        if name != "ngram":
            curve_models[name] = _neural_cfg(models[name], neural.get("overrides"))
    folds_cfg = lc.get("n_folds", 3)
    n_folds = {int(k): int(v) for k, v in folds_cfg.items()} if isinstance(folds_cfg, Mapping) else int(folds_cfg)
    overrides = {int(n): {m: dict(v) for m, v in (per or {}).items()}
                 for n, per in (lc.get("neural_overrides") or {}).items()}
    n_seeds, workers = int(lc.get("seeds", 2)), int(lc.get("workers", 2))
    catalogue_mode = str(lc.get("catalogue", "largest"))
    base_n = len(corpus)
    seed = int(spec.seed)
    largest = max(sizes)
    cache: dict[int, PoseCorpus] = {}

    def corpus_for_size(n: int) -> PoseCorpus:
        if n not in cache:
            if generator is not None:
                cache[n] = generator(n)
            elif catalogue_mode == "largest":
                if largest not in cache:
                    say(f"learning curve: generating {largest} motions (one catalogue for every size)")
                    cache[largest] = (corpus if largest == base_n and spec.source == "default"
                                      else synthetic_corpus(largest, seed=seed))
                cache[n] = nested_subset(cache[largest], n)
            else:
                say(f"learning curve: generating {n} motions")
                cache[n] = corpus if n == base_n and spec.source == "default" else synthetic_corpus(n, seed=seed)
        return cache[n]

    cv_cfg = dict(cfg.get("cv") or {})
    fold_seed = cv_cfg.get("fold_seed")
    main_is_default = generator is None and spec.source == "default"
    same_tokens = catalogue_mode == "per_size" or largest == base_n
    job_dirs = {}
    folds_at_base = n_folds.get(base_n) if isinstance(n_folds, Mapping) else n_folds
    if main_is_default and same_tokens and folds_at_base == int(cv_cfg.get("n_folds", 5)):
        # the point of the main corpus is the Table II / neural job already done: reuse it
        job_dirs[(base_n, label)] = run / "sweep" / job_dirname(best_cfg)
        for name in curve_models:
            if name != label and (run / "neural" / name / "seed0" / "metrics.json").exists():
                job_dirs[(base_n, name)] = run / "neural" / name / "seed0"

    def corpus_spec(n: int) -> dict:
        if n == base_n and main_is_default and same_tokens:
            return spec.to_dict()
        out = {"source": "synthetic", "path": None, "seed": seed, "n_motions": n}
        if catalogue_mode == "largest" and generator is None:
            out["catalogue_of_n_motions"] = largest
        return out

    df = run_learning_curve(corpus_for_size, sizes, curve_models, root_dir=run / "learning_curve",
                            n_folds=n_folds, seed=int(cfg.get("seed", 0)), fold_seed=fold_seed,
                            corpus_spec=corpus_spec, job_dirs=job_dirs, size_overrides=overrides,
                            fit=fit, tensorboard=tb, progress=say, seeds=n_seeds, workers=workers)
    df.to_csv(run / "learning_curve" / "learning_curve.csv", index=False)
    from motionlm.viz.tables import learning_curve_figure

    fig = learning_curve_figure(df, run / "learning_curve" / "learning_curve.png")
    tab = curve_table(df)
    sd = df.pivot(index="n_motions", columns="model", values="seed_sd").reindex(columns=list(tab.columns))
    shown = tab.copy().astype(object)
    for n in tab.index:
        for m in tab.columns:
            v, e = tab.loc[n, m], sd.loc[n, m]
            shown.loc[n, m] = "–" if v != v else (f"{v:.4f} ± {e:.4f}" if e == e else f"{v:.4f}")
    sizes_info = df.groupby("n_motions")[["n_tokens", "vocabulary", "n_folds"]].first()
    shown = pd.concat([sizes_info, shown], axis=1).reset_index()
    text = verdict(df, baseline=label) if len(curve_models) > 1 else ""
    summary["learning_curve"] = {f"{int(r['n_motions'])}/{r['model']}": (None if math.isnan(r["pooled_ppl"])
                                                                          else float(r["pooled_ppl"]))
                                 for _, r in df.iterrows()}
    cat_text = (f"every corpus tokenised by one catalogue, fitted on the largest ({largest} motions; the smaller "
                "corpora are its nested subsets, so a pose has the same token at every size; the vocabulary "
                "column counts the shape poses a corpus shows)"
                if catalogue_mode == "largest" else "each corpus tokenised by its own catalogue")
    rep.heading("Learning curve: do neural models overtake n-grams?").text(
        f"Corpora of {', '.join(map(str, sizes))} generated motions (the generator of the default corpus, seed "
        f"{seed}), {cat_text}; the best Table II n-gram configuration ({label}) and both neural models at each "
        f"size, the neural models trained to early-stopping convergence (no epoch cap: per-size settings "
        f"{overrides or 'none'}) with {n_seeds} seeds each (mean ± sd over seeds). Folds per size: {n_folds}. "
        "The main job runs this reduced curve; `python experiments/reproduce.py experiment=learning_curve` the "
        "full one (140 to 7000 motions). Pooled CV perplexity:\n\n"
        + frame_to_markdown(shown, columns=list(shown.columns)) + (f"\n{text}\n" if text else ""))
    rep.figure(fig, "Learning curve: pooled CV perplexity against corpus size (error bars: sd over seeds for the "
                    "neural models, over folds for the n-gram)")


__all__ = ["run_reproduce", "ReproduceResult", "Progress", "STAGES"]
