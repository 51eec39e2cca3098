"""Sampling pose sentences from any Scorer.

``sample(scorer, n, seed=0, temperature=1.0)`` draws ``n`` sentences, each token from
P(token | history)^(1/temperature) (renormalised) until ``</s>``: the distribution the model
defines, for any model behind the Scorer protocol (n-grams, neural models, mixtures). ``<s>``
and ``<unk>`` are never drawn (``<unk>`` stands for every unseen word, it is no pose). All
sentences advance in lockstep, one batched ``logprobs`` call per position, and every draw comes
from ``numpy.random.default_rng(seed)``: the same scorer and seed give the same sentences.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from motionlm.errors import ConfigError
from motionlm.lm.scoring import BOS, EOS, UNK, Scorer


def sample(scorer: Scorer, n: int, *, seed: int = 0, temperature: float = 1.0, max_length: int = 200,
           batch_size: int = 512) -> list[list[str]]:
    """``n`` sentences (lists of tokens, without ``<s>``/``</s>``) drawn from ``scorer``.

    temperature: > 0; 1 samples the model's own distribution, lower sharpens it, higher flattens it.
    max_length: a sentence that has not ended after this many tokens is cut there (a model whose
        ``</s>`` probability is tiny would otherwise never stop).
    """
    if isinstance(n, bool) or not isinstance(n, int) or n < 0:
        raise ConfigError(f"sample: n must be an int >= 0, got {n!r}")
    if not (isinstance(temperature, (int, float)) and math.isfinite(temperature) and temperature > 0):
        raise ConfigError(f"sample: temperature must be a finite number > 0, got {temperature!r}")
    if isinstance(max_length, bool) or not isinstance(max_length, int) or max_length < 1:
        raise ConfigError(f"sample: max_length must be an int >= 1, got {max_length!r}")
    vocab = scorer.vocab
    tokens = vocab.tokens
    banned = [vocab.get(t) for t in (BOS, UNK)]
    banned = [i for i in banned if i is not None]
    eos = vocab.eos_id
    rng = np.random.default_rng(seed)
    out: list[list[str]] = []
    for start in range(0, n, batch_size):
        m = min(batch_size, n - start)
        states: list = [scorer.initial_state() for _ in range(m)]
        sents: list[list[str]] = [[] for _ in range(m)]
        active = list(range(m))
        for _ in range(max_length):  # every active sentence has the same length: the step count
            if not active:
                break
            rows = np.asarray(scorer.logprobs([states[i] for i in active]), dtype=np.float64)
            rows[:, banned] = -np.inf
            choice = _draw(rows, temperature, rng)
            still = []
            for i, tok in zip(active, choice.tolist()):
                if tok == eos:
                    continue
                sents[i].append(tokens[tok])
                states[i] = scorer.advance(states[i], tok)
                still.append(i)
            active = still
        out.extend(sents)
    return out


def _draw(log10_rows: np.ndarray, temperature: float, rng: np.random.Generator) -> np.ndarray:
    """One token per row from p ∝ 10^(row / temperature), by inverse CDF (one uniform per row)."""
    z = log10_rows * (math.log(10.0) / temperature)
    z -= np.max(z, axis=1, keepdims=True)
    p = np.exp(z)
    cdf = np.cumsum(p, axis=1)
    total = cdf[:, -1]
    if not np.all(np.isfinite(total)) or np.any(total <= 0):
        raise ConfigError("sample: the model gives every drawable token probability 0 in some state")
    u = rng.random(len(p)) * total
    idx = (cdf < u[:, None]).sum(axis=1)
    return np.minimum(idx, p.shape[1] - 1)


def write_samples(sentences: Sequence[Sequence[str]], path) -> object:
    """The sentences as SRILM text (one per line, tokens separated by spaces), written atomically."""
    from motionlm._io import atomic_write_text

    return atomic_write_text(path, "".join(" ".join(s) + "\n" for s in sentences))


__all__ = ["sample", "write_samples"]
