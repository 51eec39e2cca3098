"""k-fold cross-validated perplexity for any model, and the one metrics.json schema.

Both the n-gram sweep and neural training call :func:`cross_validate` with a ``fit`` function
that turns training sentences into a Scorer; perplexity always goes through
:func:`motionlm.lm.scoring.perplexity`, so the numbers of every model stand in one table.

A fold whose model cannot be estimated (``EstimationError``, e.g. a zero modified-KN
count-of-count) is recorded as a failed fold with the reason; the caller decides whether the
configuration as a whole failed (``CVResult.status``).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Callable, Mapping, Sequence

import numpy as np

from motionlm.corpus import Fold, PoseCorpus
from motionlm.errors import MotionLMError
from motionlm.lm.scoring import PerplexityResult, Scorer, perplexity

METRICS_SCHEMA_VERSION = 1

#: fit(train_sentences, fold) -> Scorer. ``fold`` is the Fold (its index seeds per-fold choices).
FitFn = Callable[[list[list[str]], Fold], Scorer]


@dataclass(frozen=True)
class SentenceScores:
    """Per test sentence of one fold: its corpus index, its log10 probability (the sum over its
    scored events, ``</s>`` included, as perplexity() sums them) and its number of scored events
    (words + ``</s>`` - OOVs - zeroprobs: the sentence's share of the ppl denominator). What the
    paired significance tests of ``motionlm.study.significance`` compare model against model."""

    motion: tuple[int, ...]
    logprob: tuple[float, ...]
    scored: tuple[int, ...]

    def to_dict(self) -> dict:
        return {"motion": list(self.motion), "logprob": list(self.logprob), "scored": list(self.scored)}

    @classmethod
    def from_result(cls, motions: Sequence[int], result: PerplexityResult) -> "SentenceScores":
        n = len(motions)
        parts: list[list[float]] = [[] for _ in range(n)]
        scored = [0] * n
        for t in result.tokens or ():
            if t.kind == "ok":
                parts[t.sentence].append(t.log10_prob)
                scored[t.sentence] += 1
        lp = [math.fsum(p) for p in parts]
        return cls(tuple(int(m) for m in motions), tuple(lp), tuple(scored))


@dataclass(frozen=True)
class FoldResult:
    fold: int
    result: PerplexityResult | None
    error: str | None = None
    extra: Mapping[str, object] = field(default_factory=dict)
    sentences: SentenceScores | None = None

    @property
    def ok(self) -> bool:
        return self.result is not None

    def to_dict(self) -> dict:
        d = {"fold": self.fold, "status": "ok" if self.ok else "failed", "error": self.error}
        if self.result is not None:
            d.update(self.result.to_dict())
        d.update(dict(self.extra))
        if self.sentences is not None:
            d["sentence_scores"] = self.sentences.to_dict()
        return d


@dataclass(frozen=True)
class CVResult:
    folds: tuple[FoldResult, ...]

    @property
    def ok_folds(self) -> list[FoldResult]:
        return [f for f in self.folds if f.ok]

    @property
    def status(self) -> str:
        """'ok' when every fold was estimated, else 'failed' (SRILM's reason in ``error``)."""
        return "ok" if len(self.ok_folds) == len(self.folds) else "failed"

    @property
    def error(self) -> str | None:
        errs = [f"fold {f.fold}: {f.error}" for f in self.folds if not f.ok]
        return "; ".join(errs) or None

    @property
    def pooled(self) -> PerplexityResult | None:
        ok = self.ok_folds
        if not ok:
            return None
        total = ok[0].result
        for f in ok[1:]:
            total = total + f.result
        return total

    def _fold_values(self, attr: str) -> np.ndarray:
        return np.array([getattr(f.result, attr) for f in self.ok_folds], dtype=float)

    @property
    def mean_ppl(self) -> float:
        v = self._fold_values("ppl")
        return float(v.mean()) if v.size else math.nan

    @property
    def std_ppl(self) -> float:
        v = self._fold_values("ppl")
        return float(v.std(ddof=1)) if v.size > 1 else math.nan

    @property
    def mean_ppl1(self) -> float:
        v = self._fold_values("ppl1")
        return float(v.mean()) if v.size else math.nan

    def to_metrics(self, *, kind: str, config: Mapping[str, object], provenance: Mapping[str, object] | None = None,
                   extra: Mapping[str, object] | None = None) -> dict:
        """The metrics.json every sweep and training job writes (schema version 1).

        kind: 'ngram' | 'lstm' | 'transformer'; config: the flattened job configuration.
        """
        pooled = self.pooled
        return {
            "schema": METRICS_SCHEMA_VERSION,
            "kind": kind,
            "status": self.status,
            "error": self.error,
            "config": dict(config),
            "n_folds": len(self.folds),
            "folds_ok": len(self.ok_folds),
            "folds": [f.to_dict() for f in self.folds],
            "mean_ppl": self.mean_ppl,
            "std_ppl": self.std_ppl,
            "mean_ppl1": self.mean_ppl1,
            "pooled": pooled.to_dict() if pooled is not None else None,
            "provenance": dict(provenance or {}),
            **dict(extra or {}),
        }


def cross_validate(
    corpus: PoseCorpus,
    fit: FitFn,
    *,
    n_folds: int = 5,
    seed: int | None = None,
    folds: Sequence[Fold] | None = None,
    progress: Callable[[int, FoldResult], None] | None = None,
) -> CVResult:
    """Fit on each fold's training motions, score its test motions with SRILM's ppl rules.

    The vocabulary and everything else a model learns must come from ``train`` only; test words
    outside it are OOVs (excluded and counted). A fold whose fit raises a MotionLMError is a
    failed fold (its message kept); any other exception propagates (it is a bug).
    """
    folds = list(folds) if folds is not None else corpus.folds(n_folds, seed=seed)
    sentences = corpus.token_lists()
    results = []
    for fold in folds:
        train = [sentences[i] for i in fold.train]
        test = [sentences[i] for i in fold.test]
        try:
            model = fit(train, fold)
            res = perplexity(model, test, per_token=True)
            fr = FoldResult(fold.index, dataclasses.replace(res, tokens=None),
                            sentences=SentenceScores.from_result(fold.test, res))
        except MotionLMError as exc:
            fr = FoldResult(fold.index, None, error=f"{type(exc).__name__}: {exc}")
        results.append(fr)
        if progress is not None:
            progress(fold.index, fr)
    return CVResult(tuple(results))


__all__ = ["CVResult", "FoldResult", "SentenceScores", "cross_validate", "METRICS_SCHEMA_VERSION"]
