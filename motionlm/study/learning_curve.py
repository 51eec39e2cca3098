"""The learning-curve experiment: cross-validated perplexity against corpus size, per model.

Answers whether (and from which corpus size) neural models overtake the n-gram model on pose
sentences. Each (size, model) point is one sweep job (:func:`motionlm.study.jobs.run_cv_job`) in
``<root>/n=<size>/<model>/``, so an interrupted curve resumes where it stopped.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Callable, Mapping, Sequence

import numpy as np
import pandas as pd

from motionlm._io import json_float
from motionlm.corpus import PoseCorpus
from motionlm.errors import ConfigError
from motionlm.study.compare import short_error
from motionlm.study.jobs import CVSettings, run_cv_job

CURVE_COLUMNS = ["n_motions", "model", "kind", "status", "pooled_ppl", "seed_sd", "seeds", "mean_ppl", "std_ppl",
                 "n_folds", "n_tokens", "vocabulary", "elapsed_s", "reused", "error"]


def nested_subset(corpus: PoseCorpus, n: int) -> PoseCorpus:
    """The first ``n`` motions as :func:`motionlm.prepare.default_corpus` would pick them for a
    corpus of ``n`` (trials 0..ceil(n / tasks) - 1 of every task, task by task, the first n kept),
    taken from a larger corpus of the same generator: its tokens, its catalogue. A corpus without
    the generator's ``task``/``trial`` metadata gives its first n motions."""
    if n > len(corpus):
        raise ConfigError(f"learning curve: a subset of {n} motions from a corpus of {len(corpus)}")
    metas = [s.meta for s in corpus.sentences]
    if not all("task" in m and "trial" in m for m in metas):
        return corpus.subset(range(n))
    tasks = list(dict.fromkeys(str(m["task"]) for m in metas))
    per = math.ceil(n / len(tasks))
    picked = [i for i, m in enumerate(metas) if int(m["trial"]) < per][:n]
    return corpus.subset(picked)


def run_learning_curve(
    corpus_for_size: Callable[[int], PoseCorpus],
    sizes: Sequence[int],
    models: Mapping[str, Mapping],
    *,
    root_dir: str | Path,
    n_folds: int | Mapping[int, int] = 5,
    seed: int = 0,
    fold_seed: int | None = None,
    corpus_spec: Callable[[int], Mapping] | None = None,
    job_dirs: Mapping[tuple[int, str], str | Path] | None = None,
    size_overrides: Mapping[int, Mapping[str, Mapping]] | None = None,
    fit: Callable | None = None,
    tensorboard: bool = True,
    progress: Callable[[str], None] | None = None,
    seeds: int = 1,
    workers: int = 1,
) -> pd.DataFrame:
    """Cross-validate every model of ``models`` (name -> model config) at every corpus size.

    corpus_for_size(n) -> the corpus of n motions (the same generator for every size).
    n_folds: one k for all sizes, or size -> k (fewer folds for the largest corpora).
    size_overrides: size -> model name -> settings merged into that model's config at that size
        (e.g. ``{7000: {"lstm": {"epochs": 2}}}`` to cap training on the largest corpus).
    corpus_spec(n): what identifies the corpus of size n in each job's config (default
        ``{"n_motions_requested": n}``).
    job_dirs: (size, model) -> run directory of a job done elsewhere with the same configuration
        (e.g. the Table II job of the best n-gram), reused instead of recomputed.
    seeds: every model that draws numbers (not an n-gram) is trained with seeds seed .. seed +
        seeds - 1 (``<root>/n=<size>/<model>/seed<k>/``); its row holds the mean pooled ppl over
        them and their standard deviation (``seed_sd``).
    workers: processes the jobs run in side by side (:func:`motionlm.study.jobs.run_jobs`).
    Returns one row per (size, model), columns CURVE_COLUMNS.
    """
    if not sizes:
        raise ConfigError("learning_curve.sizes is empty; give corpus sizes such as [140, 700, 1400, 7000]")
    if not models:
        raise ConfigError("learning_curve.models is empty; give at least one model configuration")
    from motionlm.study.jobs import JobSpec, run_jobs

    specs: list[JobSpec] = []
    where: list[tuple[int, str, int]] = []
    info: dict[int, tuple[int, int, int]] = {}
    for n in sizes:
        corpus = corpus_for_size(int(n))
        k = int(n_folds[n]) if isinstance(n_folds, Mapping) else int(n_folds)
        info[int(n)] = (k, corpus.n_tokens, len(corpus.vocabulary()))
        spec = dict(corpus_spec(int(n))) if corpus_spec is not None else {"n_motions_requested": int(n)}
        for name, base in models.items():
            cfg = {**dict(base), **dict((size_overrides or {}).get(n, {}).get(name, {}))}
            n_seeds = 1 if str(cfg.get("kind")) == "ngram" else int(seeds)  # an n-gram draws no numbers
            for s in range(n_seeds):
                default_dir = Path(root_dir) / f"n={n}" / name / (f"seed{s}" if n_seeds > 1 else "")
                run_dir = Path((job_dirs or {}).get((n, name)) or default_dir) if s == 0 else default_dir
                specs.append(JobSpec(corpus=corpus, model_cfg=cfg, run_dir=run_dir,
                                     cv=CVSettings(n_folds=k, seed=seed + s, fold_seed=fold_seed), corpus_spec=spec,
                                     tensorboard=tensorboard))
                where.append((int(n), name, s))
    if progress:
        progress(f"learning curve: {len(specs)} jobs ({len(sizes)} sizes x {len(models)} models, neural models x "
                 f"{seeds} seeds) in {max(1, min(workers, len(specs)))} process(es)")
    outcomes = run_jobs(specs, workers=workers, fit=fit,
                        progress=(lambda m: progress(f"learning curve: {m}")) if progress else None)
    rows = []
    for n in sizes:
        k, n_tokens, vocab = info[int(n)]
        for name in models:
            outs = [o for (nn, mm, _), o in zip(where, outcomes) if nn == int(n) and mm == name]
            ok = [o for o in outs if o.metrics.get("status") == "ok"]
            ppl = [o.pooled_ppl for o in ok]
            m0 = outs[0].metrics
            rows.append({
                "n_motions": int(n), "model": name, "kind": m0.get("kind"),
                "status": "ok" if len(ok) == len(outs) else "failed",
                "pooled_ppl": float(np.mean(ppl)) if ppl else math.nan,
                "seed_sd": float(np.std(ppl, ddof=1)) if len(ppl) > 1 else math.nan, "seeds": len(ok),
                "mean_ppl": float(np.mean([json_float(o.metrics.get("mean_ppl")) for o in ok])) if ok else math.nan,
                "std_ppl": float(np.mean([json_float(o.metrics.get("std_ppl")) for o in ok])) if ok else math.nan,
                "n_folds": k, "n_tokens": n_tokens, "vocabulary": vocab,
                "elapsed_s": float(sum(json_float(o.metrics.get("elapsed_s"), 0.0) for o in outs)),
                "reused": all(o.reused for o in outs),
                "error": "; ".join(short_error(o.metrics.get("error")) for o in outs if o.metrics.get("error")) or None,
            })
    return pd.DataFrame(rows, columns=CURVE_COLUMNS)


def curve_table(df: pd.DataFrame, *, value: str = "pooled_ppl") -> pd.DataFrame:
    """Sizes as rows, models as columns (``value``; NaN where a point failed)."""
    return df.pivot(index="n_motions", columns="model", values=value).reindex(columns=list(dict.fromkeys(df["model"])))


def verdict(df: pd.DataFrame, *, baseline: str, value: str = "pooled_ppl") -> str:
    """One sentence per challenger: at which sizes it beats ``baseline``, or that it never does."""
    tab = curve_table(df, value=value)
    if baseline not in tab.columns:
        raise ConfigError(f"verdict: baseline {baseline!r} is not among the models {list(tab.columns)}")
    lines = []
    for model in tab.columns:
        if model == baseline:
            continue
        wins = [int(n) for n in tab.index if tab.loc[n, model] < tab.loc[n, baseline]]
        if not wins:
            lines.append(f"{model} never beats {baseline} (sizes {', '.join(map(str, tab.index))}).")
        else:
            first = wins[0]
            lines.append(f"{model} beats {baseline} from {first} motions "
                         f"({tab.loc[first, model]:.3f} vs {tab.loc[first, baseline]:.3f}); "
                         f"it is better at {len(wins)} of {len(tab.index)} sizes.")
    return " ".join(lines)


__all__ = ["run_learning_curve", "nested_subset", "curve_table", "verdict", "CURVE_COLUMNS"]
