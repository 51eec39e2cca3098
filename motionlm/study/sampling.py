"""How sentences sampled from a model compare with real (held-out) pose sentences.

For each model (:func:`sampling_stats`, one row of ``sampling.csv``):

- ``js_support_families``: Jensen-Shannon divergence (base 2, in [0, 1]) between the
  distributions of support poses (the family of a shape pose: ``LFRF_3`` -> ``LFRF``) in the
  samples and in the reference sentences;
- ``js_tokens``: the same for the shape-pose tokens themselves;
- ``unseen_transition_share``: the share of the samples' transitions (consecutive pose pairs)
  that never occur in the training corpus;
- ``impossible_share``: the share of the samples' transitions that are physically impossible
  successions: a hand released while a hand grasps in the same step, both feet lifted at once,
  a destination whose support pose never occurs in the training corpus, or a pose with no
  support at all (the reference corpus's own share is printed beside: segmented motion at frame
  resolution shows a few of these too);
- ``mean_length`` and ``corpus_mean_length``: poses per sentence in the samples and in the
  reference.

The reference sentences should be held out from the model's training (the reproduce job samples
fold-0 models and compares with fold 0's test motions); ``train`` is what the model saw.
"""

from __future__ import annotations

import math
from collections import Counter
from typing import Iterable, Mapping, Sequence

import numpy as np

SAMPLING_COLUMNS = ["model", "js_support_families", "js_tokens", "unseen_transition_share", "impossible_share",
                    "mean_length", "corpus_mean_length"]


def support_family(token: str) -> str:
    """'LFRF_3' -> 'LFRF' (the support pose of a shape pose); a name without '_k' is its own family."""
    head, sep, tail = token.rpartition("_")
    return head if sep and tail.isdigit() else token


def js_divergence(p: Mapping[str, float], q: Mapping[str, float]) -> float:
    """Jensen-Shannon divergence (bits) of two count or probability mappings; 0 for equal ones."""
    keys = sorted(set(p) | set(q))
    a = np.array([float(p.get(k, 0.0)) for k in keys])
    b = np.array([float(q.get(k, 0.0)) for k in keys])
    if a.sum() <= 0 or b.sum() <= 0:
        return math.nan
    a, b = a / a.sum(), b / b.sum()
    m = (a + b) / 2

    def kl(x: np.ndarray) -> float:
        nz = x > 0
        return float(np.sum(x[nz] * np.log2(x[nz] / m[nz])))

    return max(0.0, min(1.0, (kl(a) + kl(b)) / 2))


def _mask(token: str) -> int | None:
    from motionlm.errors import UnknownTokenError
    from motionlm.planning.task import token_mask

    try:
        return token_mask(token)
    except (UnknownTokenError, KeyError, ValueError):
        return None


_FEET, _HANDS = 0b0011, 0b1100  # LIMB_ORDER: LF, RF, LH, RH


def impossible_transition(a: str, b: str, known_families: set[str]) -> bool:
    """Whether the succession a -> b is physically impossible (see the module docstring)."""
    if support_family(b) not in known_families:
        return True
    ma, mb = _mask(a), _mask(b)
    if ma is None or mb is None or mb == 0:
        return True
    feet, hands = _FEET, _HANDS
    if (ma & feet) == feet and not (mb & feet):
        return True  # both feet lifted at once
    released, grasped = ma & ~mb & hands, mb & ~ma & hands
    return bool(released and grasped)  # a hand released while a hand grasps


def transitions(sentences: Iterable[Sequence[str]]) -> list[tuple[str, str]]:
    return [(s[i], s[i + 1]) for s in sentences for i in range(len(s) - 1)]


def sampling_stats(label: str, samples: Sequence[Sequence[str]], reference: Sequence[Sequence[str]],
                   train: Sequence[Sequence[str]]) -> dict:
    """One row of sampling.csv (columns SAMPLING_COLUMNS) for the samples of model ``label``."""
    tok_s = Counter(t for s in samples for t in s)
    tok_r = Counter(t for s in reference for t in s)
    fam_s = Counter(support_family(t) for t in tok_s.elements())
    fam_r = Counter(support_family(t) for t in tok_r.elements())
    seen = set(transitions(train))
    families = {support_family(t) for s in train for t in s}
    trans = transitions(samples)
    n_t = len(trans)
    return {
        "model": label,
        "js_support_families": js_divergence(fam_s, fam_r),
        "js_tokens": js_divergence(tok_s, tok_r),
        "unseen_transition_share": (sum(t not in seen for t in trans) / n_t) if n_t else math.nan,
        "impossible_share": (sum(impossible_transition(a, b, families) for a, b in trans) / n_t) if n_t else math.nan,
        "mean_length": float(np.mean([len(s) for s in samples])) if samples else math.nan,
        "corpus_mean_length": float(np.mean([len(s) for s in reference])) if reference else math.nan,
    }


def distributions(sentences: Sequence[Sequence[str]]) -> dict:
    """Support-family shares and sentence lengths: what the sampling figure draws."""
    fam = Counter(support_family(t) for s in sentences for t in s)
    total = sum(fam.values()) or 1
    return {"families": {k: v / total for k, v in fam.items()}, "lengths": [len(s) for s in sentences]}


__all__ = ["SAMPLING_COLUMNS", "support_family", "js_divergence", "impossible_transition", "sampling_stats",
           "transitions", "distributions"]
