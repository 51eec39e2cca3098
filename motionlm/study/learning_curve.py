"""The learning-curve experiment: cross-validated perplexity against corpus size, per model.

Answers whether (and from which corpus size) neural models overtake the n-gram model on pose
sentences. Each (size, model) point is one sweep job (:func:`motionlm.study.jobs.run_cv_job`) in
``<root>/n=<size>/<model>/``, so an interrupted curve resumes where it stopped.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Callable, Mapping, Sequence

import pandas as pd

from motionlm._io import json_float
from motionlm.corpus import PoseCorpus
from motionlm.errors import ConfigError
from motionlm.study.compare import short_error
from motionlm.study.jobs import CVSettings, run_cv_job

CURVE_COLUMNS = ["n_motions", "model", "kind", "status", "pooled_ppl", "mean_ppl", "std_ppl", "n_folds",
                 "n_tokens", "vocabulary", "elapsed_s", "reused", "error"]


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
    Returns one row per (size, model), columns CURVE_COLUMNS.
    """
    if not sizes:
        raise ConfigError("learning_curve.sizes is empty; give corpus sizes such as [140, 700, 1400, 7000]")
    if not models:
        raise ConfigError("learning_curve.models is empty; give at least one model configuration")
    rows = []
    for n in sizes:
        corpus = corpus_for_size(int(n))
        k = int(n_folds[n]) if isinstance(n_folds, Mapping) else int(n_folds)
        cv = CVSettings(n_folds=k, seed=seed, fold_seed=fold_seed)
        spec = dict(corpus_spec(int(n))) if corpus_spec is not None else {"n_motions_requested": int(n)}
        for name, base in models.items():
            cfg = {**dict(base), **dict((size_overrides or {}).get(n, {}).get(name, {}))}
            if progress:
                progress(f"learning curve: n={n} motions, {name} ({k}-fold)")
            run_dir = Path((job_dirs or {}).get((n, name)) or Path(root_dir) / f"n={n}" / name)
            out = run_cv_job(corpus, cfg, run_dir=run_dir, cv=cv, corpus_spec=spec, fit=fit, tensorboard=tensorboard)
            m = out.metrics
            ok = m.get("status") == "ok"
            rows.append({
                "n_motions": int(n), "model": name, "kind": m.get("kind"), "status": m.get("status"),
                "pooled_ppl": out.pooled_ppl if ok else math.nan,
                "mean_ppl": json_float(m.get("mean_ppl")) if ok else math.nan,
                "std_ppl": json_float(m.get("std_ppl")) if ok else math.nan,
                "n_folds": k, "n_tokens": corpus.n_tokens, "vocabulary": len(corpus.vocabulary()),
                "elapsed_s": json_float(m.get("elapsed_s")), "reused": out.reused,
                "error": short_error(m.get("error")) or None,
            })
            if progress:
                shown = f"{out.pooled_ppl:.4f}" if ok else f"FAILED ({short_error(m.get('error'))})"
                progress(f"    pooled ppl {shown}{' (reused)' if out.reused else ''}")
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


__all__ = ["run_learning_curve", "curve_table", "verdict", "CURVE_COLUMNS"]
