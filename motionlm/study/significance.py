"""Paired significance of perplexity differences: bootstrap intervals and permutation tests.

Two models cross-validated on the same folds of the same corpus scored the same test sentences;
their per-sentence log10 probabilities (``sentence_scores`` in each fold of metrics.json, written
by :func:`motionlm.lm.crossval.cross_validate`) are paired by sentence. For a pair (a, b):

- ``delta_log10_prob_per_token`` = (sum_i L_a(i) - sum_i L_b(i)) / sum_i n(i): the difference of
  the log10 likelihoods per scored event (``n(i)``: the sentence's scored events, ``</s>``
  included: the denominator of the perplexity). Positive: model a gives the test text the higher
  probability (the lower perplexity): ``log10 ppl_b - log10 ppl_a`` when both score the same
  events.
- ``ci_low``, ``ci_high``: the 95 % percentile interval of a paired bootstrap over sentences
  (``n_boot`` resamples). A model reported over several seeds (a neural model trained with seeds
  0, 1, 2) enters as the mean over its seeds, and each bootstrap replicate also resamples its
  seeds with replacement (a two-level bootstrap), so the interval carries the seed spread.
- ``p_value``: the paired sign-flip permutation test over sentences (``n_perm`` random flips of
  the per-sentence differences of the seed means; two-sided, ``(1 + #{|T*| >= |T|}) / (1 +
  n_perm)``; exactly 1 for identical models). When either model has several seeds the p-value is
  the larger of that and the two-sided p-value of the two-level bootstrap (``2 min(P*(T* <= 0),
  P*(T* >= 0))``): a difference counts only when it stands out from both the sentence sampling
  and the training-seed spread (an intersection-union test, conservative).
- A difference is *significant* when ``p_value < alpha`` (0.05) and the interval excludes 0.

Every random draw comes from ``numpy.random.default_rng(seed)``: the same inputs and seed give
the same table.
"""

from __future__ import annotations

import itertools
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from motionlm.errors import ConfigError

#: the columns of significance.csv, in this order (other tools read the file)
SIGNIFICANCE_COLUMNS = ["model_a", "model_b", "delta_log10_prob_per_token", "ci_low", "ci_high", "p_value",
                        "n_sentences"]
ALPHA = 0.05
N_BOOT = 10_000
N_PERM = 10_000
_CHUNK = 2_000_000  # bootstrap cells per chunk (replicates x sentences): bounded memory on big corpora


@dataclass(frozen=True)
class SentenceTable:
    """One model's per-sentence scores over its seeds: ``logprob[s, i]`` of seed ``s`` on corpus
    sentence ``motion[i]`` (sorted), ``scored[i]`` its scored events."""

    label: str
    motion: np.ndarray
    logprob: np.ndarray
    scored: np.ndarray

    @property
    def n_seeds(self) -> int:
        return int(self.logprob.shape[0])


def fold_sentence_scores(metrics: Mapping, *, where: str = "metrics.json") -> dict[int, tuple[float, int]] | None:
    """{corpus index: (log10 prob, scored events)} over every fold of one job's metrics.json;
    None when the job has no per-sentence scores (written before they were recorded) or failed."""
    if metrics.get("status") != "ok":
        return None
    out: dict[int, tuple[float, int]] = {}
    for fold in metrics.get("folds") or []:
        scores = fold.get("sentence_scores") if isinstance(fold, Mapping) else None
        if not isinstance(scores, Mapping):
            return None
        try:
            motion, lp, scored = scores["motion"], scores["logprob"], scores["scored"]
        except KeyError as exc:
            raise ConfigError(f"{where}: fold {fold.get('fold')}: sentence_scores lacks {exc}") from None
        if not (len(motion) == len(lp) == len(scored)):
            raise ConfigError(f"{where}: fold {fold.get('fold')}: sentence_scores has lists of different lengths "
                              f"({len(motion)}, {len(lp)}, {len(scored)})")
        for m, v, n in zip(motion, lp, scored):
            if int(m) in out:
                raise ConfigError(f"{where}: sentence {m} is scored in two folds; not a cross-validation result")
            out[int(m)] = (float(v), int(n))
    return out or None


def sentence_table(label: str, seeds: Sequence[Mapping[int, tuple[float, int]]]) -> SentenceTable:
    """Stack one model's seeds (each :func:`fold_sentence_scores`) on the sentences all of them scored."""
    if not seeds:
        raise ConfigError(f"significance: {label}: no per-sentence scores")
    common = sorted(set.intersection(*(set(s) for s in seeds)))
    motion = np.array(common, dtype=np.int64)
    logprob = np.array([[s[m][0] for m in common] for s in seeds], dtype=np.float64)
    scored = np.array([seeds[0][m][1] for m in common], dtype=np.int64)
    return SentenceTable(label, motion, logprob, scored)


def _align(a: SentenceTable, b: SentenceTable) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    common, ia, ib = np.intersect1d(a.motion, b.motion, assume_unique=True, return_indices=True)
    if common.size == 0:
        raise ConfigError(f"significance: {a.label} and {b.label} share no scored sentence (other corpora or folds?)")
    return a.logprob[:, ia], b.logprob[:, ib], a.scored[ia]


def _two_level_bootstrap(la: np.ndarray, lb: np.ndarray, n: np.ndarray, rng: np.random.Generator,
                         n_boot: int) -> np.ndarray:
    """T* per replicate: sentences resampled with replacement, each model's seeds too."""
    k = n.size
    out = np.empty(n_boot)
    per = max(1, _CHUNK // max(k, 1))
    for start in range(0, n_boot, per):
        r = min(per, n_boot - start)
        idx = rng.integers(0, k, size=(r, k))
        wa = rng.multinomial(la.shape[0], np.full(la.shape[0], 1.0 / la.shape[0]), size=r) / la.shape[0]
        wb = rng.multinomial(lb.shape[0], np.full(lb.shape[0], 1.0 / lb.shape[0]), size=r) / lb.shape[0]
        d = wa @ la - wb @ lb  # (r, k): per replicate the seed-resampled difference of each sentence
        num = np.take_along_axis(d, idx, axis=1).sum(axis=1)
        out[start:start + r] = num / n[idx].sum(axis=1)
    return out


def _sign_flip_p(d: np.ndarray, rng: np.random.Generator, n_perm: int) -> float:
    t = abs(float(d.sum()))
    if t == 0.0 or not np.any(d):
        return 1.0
    hits = 0
    per = max(1, _CHUNK // max(d.size, 1))
    tol = 1e-12 * max(t, 1.0)
    for start in range(0, n_perm, per):
        r = min(per, n_perm - start)
        signs = rng.integers(0, 2, size=(r, d.size)) * 2 - 1
        hits += int((np.abs(signs @ d) >= t - tol).sum())
    return (1 + hits) / (1 + n_perm)


def compare_pair(a: SentenceTable, b: SentenceTable, *, seed: int = 0, n_boot: int = N_BOOT,
                 n_perm: int = N_PERM, level: float = 0.95) -> dict:
    """One row of significance.csv for models a and b (see the module docstring)."""
    la, lb, n = _align(a, b)
    total = int(n.sum())
    if total <= 0:
        raise ConfigError(f"significance: {a.label} vs {b.label}: no scored event in the shared sentences")
    d = la.mean(axis=0) - lb.mean(axis=0)
    delta = float(d.sum() / total)
    rng = np.random.default_rng(seed)
    boot = _two_level_bootstrap(la, lb, n, rng, n_boot)
    lo, hi = np.quantile(boot, [(1 - level) / 2, 1 - (1 - level) / 2])
    p = _sign_flip_p(d, rng, n_perm)
    if la.shape[0] > 1 or lb.shape[0] > 1:
        below, above = int((boot <= 0).sum()), int((boot >= 0).sum())
        p_boot = min(1.0, 2 * (1 + min(below, above)) / (1 + n_boot)) if np.any(boot != 0) else 1.0
        p = max(p, p_boot)
    return {"model_a": a.label, "model_b": b.label, "delta_log10_prob_per_token": delta,
            "ci_low": float(lo), "ci_high": float(hi), "p_value": float(p), "n_sentences": int(n.size)}


def is_significant(row: Mapping, alpha: float = ALPHA) -> bool:
    lo, hi = float(row["ci_low"]), float(row["ci_high"])
    return float(row["p_value"]) < alpha and (lo > 0 or hi < 0)


def significance_rows(tables: Sequence[SentenceTable], pairs: Sequence[tuple[int, int]] | None = None, *,
                      seed: int = 0, n_boot: int = N_BOOT, n_perm: int = N_PERM) -> list[dict]:
    """Rows for ``pairs`` (indices into ``tables``; default every pair), each with its own stream
    drawn from ``seed`` and the pair's position, so a row does not depend on the others."""
    pairs = list(pairs) if pairs is not None else list(itertools.combinations(range(len(tables)), 2))
    return [compare_pair(tables[i], tables[j], seed=seed + 7919 * k, n_boot=n_boot, n_perm=n_perm)
            for k, (i, j) in enumerate(pairs)]


def describe(row: Mapping, alpha: float = ALPHA) -> str:
    """The row in words: which model is better, by how much, and whether that is significant."""
    a, b, delta = row["model_a"], row["model_b"], float(row["delta_log10_prob_per_token"])
    better, worse = (a, b) if delta >= 0 else (b, a)
    ci = f"95 % CI [{row['ci_low']:+.4f}, {row['ci_high']:+.4f}]"
    p = f"p = {row['p_value']:.4f}" if row["p_value"] >= 1e-4 else "p < 0.0001"
    if is_significant(row, alpha):
        return (f"{better} beats {worse} by {abs(delta):.4f} log10 per token ({ci} for {a} - {b}, {p}, "
                f"{row['n_sentences']} sentences): significant at {alpha:g}.")
    return (f"{a} and {b} differ by {delta:+.4f} log10 per token ({ci}, {p}, {row['n_sentences']} sentences): "
            f"not significant at {alpha:g}; neither is shown to be better.")


def read_job_scores(run_dir: str | Path) -> dict[int, tuple[float, int]] | None:
    path = Path(run_dir) / "metrics.json"
    try:
        metrics = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ConfigError(f"{path}: unreadable metrics.json ({exc})") from exc
    return fold_sentence_scores(metrics, where=str(path))


def nan_row(a: str, b: str, n: int = 0) -> dict:
    return {"model_a": a, "model_b": b, "delta_log10_prob_per_token": math.nan, "ci_low": math.nan,
            "ci_high": math.nan, "p_value": math.nan, "n_sentences": n}


__all__ = ["SentenceTable", "SIGNIFICANCE_COLUMNS", "ALPHA", "fold_sentence_scores", "sentence_table",
           "compare_pair", "significance_rows", "is_significant", "describe", "read_job_scores"]
