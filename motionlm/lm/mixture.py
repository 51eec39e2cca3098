"""Linear mixtures of any Scorers (n-gram, LSTM, Transformer) and EM for their weights.

    from motionlm.lm.mixture import MixtureScorer, fit_mixture_weights
    fit = fit_mixture_weights([ngram, lstm], held_out)          # EM on held-out sentences
    mix = MixtureScorer([ngram, lstm], fit.weights)
    perplexity(mix, test); plan(task, mix, translation)

``MixtureScorer`` scores ``log10(sum_i w_i P_i(next | history_i))``: every component keeps its own
state (the mixture's state is the tuple of them) and its own history rules. Components with
different vocabularies are seen through the union vocabulary (``Vocabulary.build`` of all their
tokens; the shared one when they all have the same): a token a component lacks is scored as that
component's ``<unk>`` (-inf in a closed vocabulary) and advances it with ``<unk>``.

``srilm=True`` is SRILM's ``ngram -bayes 0`` arithmetic (BayesMix with a context of 0 words): the
priors normalised as BayesMix does, ``sum_i prior_i * 10^lp_i`` in double in component order,
divided by the sum of the priors, log10 rounded to float32 (SRILM's LogP); a token a component
lacks has probability 0 under it, as in SRILM's shared vocabulary.
``motionlm.lm.ngram.mix.dynamic_mixture`` is this mode over NgramLMs.

``fit_mixture_weights`` is SRILM's compute-best-mix: EM over the tokens of held-out sentences,
the posterior responsibility of each component per token, the new weights their means.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Hashable, Sequence

import numpy as np
from numpy.typing import NDArray

from motionlm.errors import ConfigError
from motionlm.lm.scoring import LN_10, Scorer, Vocabulary, perplexity

#: how far the weights may sum from 1
WEIGHT_SUM_TOL = 1e-6


def check_weights(weights: Sequence[float], n: int, *, what: str = "weights") -> list[float]:
    """The weights as floats, or ConfigError: one per component, each finite in [0, 1], sum 1."""
    try:
        w = [float(x) for x in weights]
    except (TypeError, ValueError):
        raise ConfigError(f"{what}: expected {n} numbers (one weight per component), got {weights!r}") from None
    if len(w) != n:
        raise ConfigError(f"{what}: {len(w)} weight(s) for {n} component(s); give one weight per component, "
                          f"e.g. {[round(1 / n, 3)] * n}")
    bad = [x for x in w if not math.isfinite(x) or x < 0 or x > 1]
    if bad:
        raise ConfigError(f"{what}: {bad[0]!r} is not a weight; each must be a number in [0, 1] "
                          f"(got {w})")
    total = math.fsum(w)
    if abs(total - 1.0) > WEIGHT_SUM_TOL:
        raise ConfigError(f"{what}: the weights {w} sum to {total:.9g}, not 1; normalise them "
                          f"(e.g. {[round(x / total, 6) for x in w] if total > 0 else [round(1 / n, 3)] * n}) "
                          "or fit them with fit_mixture_weights")
    if total == 0:
        raise ConfigError(f"{what}: every weight is 0")
    return w


class _Remapped:
    """A component Scorer seen through the mixture's vocabulary (its ids, its columns)."""

    def __init__(self, scorer: Scorer, vocab: Vocabulary, *, srilm: bool) -> None:
        cv = scorer.vocab
        self.scorer = scorer
        self.vocab = vocab
        self.identity = cv == vocab
        self.cols = np.array([cv.get(t, cv.unk_id) for t in vocab.tokens], dtype=np.int64)
        self.missing = np.array([t not in cv for t in vocab.tokens], dtype=bool)
        self.zero_missing = srilm and bool(self.missing.any())
        if hasattr(scorer, "flat_log10_probs"):
            self.flat_log10_probs = self._flat

    def initial_state(self) -> Hashable:
        return self.scorer.initial_state()

    def advance(self, state: Hashable, token: int) -> Hashable:
        return self.scorer.advance(state, int(self.cols[token]))

    def logprobs(self, states: Sequence[Hashable]) -> NDArray[np.float64]:
        rows = np.asarray(self.scorer.logprobs(states), dtype=np.float64)
        if self.identity:
            return rows
        rows = rows[:, self.cols]
        if self.zero_missing:
            rows[:, self.missing] = -np.inf
        return rows

    def _flat(self, flat: NDArray[np.int64], lengths: NDArray[np.int64]) -> NDArray[np.float64]:
        flat = np.asarray(flat, dtype=np.int64)
        out = np.array(self.scorer.flat_log10_probs(flat if self.identity else self.cols[flat], lengths),
                       dtype=np.float64)
        if self.zero_missing:
            out[self.missing[flat]] = -np.inf
        return out


class MixtureScorer:
    """The Scorer of ``log10(sum_i w_i P_i)`` over any component Scorers (see the module doc).

    scorers: the components; weights: one per component, each in [0, 1], summing to 1 (else
    ConfigError). srilm: SRILM's -bayes 0 arithmetic and shared-vocabulary rule (module doc).
    State: the tuple of the components' states. ``flat_log10_probs`` exists when every component
    has it (then ``perplexity`` scores whole texts at once). A component of weight 0 is advanced
    but never scored; with one component of nonzero weight its scores are returned unchanged.

    Good: MixtureScorer([lm_a, lm_b], [0.3, 0.7])
    Bad:  MixtureScorer([lm_a, lm_b], [3, 7])      # weights must sum to 1
    """

    def __init__(self, scorers: Sequence[Scorer], weights: Sequence[float], *, srilm: bool = False) -> None:
        comps = tuple(scorers)
        if not comps:
            raise ConfigError("MixtureScorer: give at least one component scorer")
        for i, s in enumerate(comps):
            if not isinstance(s, Scorer):
                raise ConfigError(f"MixtureScorer: component {i} ({type(s).__name__}) does not implement the Scorer "
                                  "protocol (vocab, initial_state, logprobs, advance)")
        w = check_weights(weights, len(comps), what="MixtureScorer(weights=...)")
        self.components = comps
        self.weights = tuple(w)
        self.srilm = bool(srilm)
        vocabs = [s.vocab for s in comps]
        if all(v == vocabs[0] for v in vocabs[1:]):
            self.vocab = vocabs[0]
        else:
            self.vocab = Vocabulary.build(t for v in vocabs for t in v.tokens)
        self._views = tuple(_Remapped(s, self.vocab, srilm=self.srilm) for s in comps)
        # BayesMix: priors normalised by their sum; each word's mixture divided by the priors' sum
        total = 0.0
        for x in w:
            total += x
        self._priors = [x / total for x in w]
        psum = 0.0
        for p in self._priors:
            psum += p
        self._prior_sum = psum
        self._active = tuple(i for i, x in enumerate(w) if x > 0)
        if all(hasattr(v, "flat_log10_probs") for v in self._views):
            self.flat_log10_probs = self._flat_log10_probs

    def __repr__(self) -> str:
        parts = ", ".join(f"{type(c).__name__}:{w:g}" for c, w in zip(self.components, self.weights))
        return f"MixtureScorer([{parts}]{', srilm=True' if self.srilm else ''})"

    # ---- the Scorer protocol ------------------------------------------------------------------
    def initial_state(self) -> tuple:
        return tuple(v.initial_state() for v in self._views)

    def advance(self, state: Hashable, token: int) -> tuple:
        return tuple(v.advance(s, token) for v, s in zip(self._views, state))

    def logprobs(self, states: Sequence[Hashable]) -> NDArray[np.float64]:
        states = list(states)
        if not states:
            return np.zeros((0, len(self.vocab)))
        return self._combine({i: self._views[i].logprobs([s[i] for s in states]) for i in self._active})

    def _flat_log10_probs(self, flat: NDArray[np.int64], lengths: NDArray[np.int64]) -> NDArray[np.float64]:
        """log10 P of every token of whole sentences (concatenated ids, each sentence ending in
        ``</s>``), the values ``logprobs``/``advance`` give; ``perplexity`` uses it."""
        return self._combine({i: self._views[i].flat_log10_probs(flat, lengths) for i in self._active})

    def _combine(self, lps: dict[int, NDArray[np.float64]]) -> NDArray[np.float64]:
        if len(lps) == 1:
            out = next(iter(lps.values()))
        else:
            total = None
            for i, lp in lps.items():  # component order: the double sum SRILM takes
                term = self._priors[i] * np.exp(lp * LN_10)
                total = term if total is None else total + term
            with np.errstate(divide="ignore"):
                out = np.log10(total / self._prior_sum)
        if self.srilm:
            out = out.astype(np.float32).astype(np.float64)
        return out

    # ---- per-component scores -----------------------------------------------------------------
    def component_log10_probs(self, sentences: Sequence[Sequence[str]]) -> NDArray[np.float64]:
        """(K, T): each component's log10 P of every token of ``sentences`` (words and the final
        ``</s>`` of each, in order), by the mixture's vocabulary rules; -inf where a component
        gives the token no probability (an OOV or a zeroprob for it)."""
        sents = [list(s) for s in sentences]
        rows = []
        for v in self._views:
            res = perplexity(v, sents, per_token=True)
            rows.append(np.array([t.log10_prob for t in res.tokens], dtype=np.float64))
        return np.stack(rows) if rows else np.zeros((0, 0))


@dataclass(frozen=True)
class MixtureFit:
    """What :func:`fit_mixture_weights` found.

    weights: the fitted weights (sum 1). log10_likelihood[i], ppl[i]: the held-out log10
    likelihood and perplexity under the weights of iteration i (0 = the initial weights; the last
    entry is under ``weights``). n_tokens: tokens scored (words and ``</s>``; the perplexity
    denominator); n_excluded: tokens no component of nonzero initial weight gives a probability
    (OOVs for the mixture, skipped as compute-best-mix skips them).
    """

    weights: tuple[float, ...]
    log10_likelihood: tuple[float, ...]
    ppl: tuple[float, ...]
    iterations: int
    converged: bool
    n_tokens: int
    n_excluded: int


def fit_mixture_weights(scorers: Sequence[Scorer], sentences: Sequence[Sequence[str]], *,
                        init: Sequence[float] | None = None, tol: float = 1e-6, max_iter: int = 200) -> MixtureFit:
    """Mixture weights maximising the likelihood of held-out ``sentences``, by EM (SRILM's
    compute-best-mix): per token the posterior of each component, ``w_i p_i / sum_j w_j p_j``;
    the new weights are the posteriors' means. Each step never lowers the likelihood. Stops when
    the mean log10 likelihood per token changes by less than ``tol``, or after ``max_iter`` steps.

    init: starting weights (default uniform); a component with initial weight 0 stays at 0.
    Use held-out data the components were not trained on (else the most overfitted one wins).
    """
    comps = list(scorers)
    k = len(comps)
    if k == 0:
        raise ConfigError("fit_mixture_weights: give at least one component scorer")
    w0 = check_weights([1.0 / k] * k if init is None else init, k, what="fit_mixture_weights(init=...)")
    if not (isinstance(max_iter, int) and max_iter >= 0):
        raise ConfigError(f"fit_mixture_weights(max_iter={max_iter!r}): expected an integer >= 0")
    if not (isinstance(tol, (int, float)) and tol >= 0):
        raise ConfigError(f"fit_mixture_weights(tol={tol!r}): expected a number >= 0")
    lp = MixtureScorer(comps, w0).component_log10_probs(sentences)  # (K, T)
    w = np.array(w0, dtype=np.float64)
    live = w > 0
    keep = np.isfinite(lp[live]).any(axis=0)
    n = int(keep.sum())
    if n == 0:
        raise ConfigError("fit_mixture_weights: no held-out token has a probability under any component "
                          "(every token is an OOV); give held-out sentences in the models' vocabulary")
    ln_p = lp[:, keep] * LN_10  # natural logs, (K, n)
    lls: list[float] = []
    converged = False
    it = 0
    while True:
        with np.errstate(divide="ignore"):
            a = np.log(w)[:, None] + ln_p
        m = a.max(axis=0)
        lse = m + np.log(np.exp(a - m).sum(axis=0))
        lls.append(float(lse.sum() / LN_10))
        if len(lls) > 1 and abs(lls[-1] - lls[-2]) / n < tol:
            converged = True
            break
        if it >= max_iter:
            break
        post = np.exp(a - lse)
        w = post.mean(axis=1)
        w = w / w.sum()
        it += 1
    ppl = tuple(10.0 ** (-ll / n) for ll in lls)
    return MixtureFit(tuple(float(x) for x in w), tuple(lls), ppl, it, converged, n, int(len(keep) - n))


__all__ = ["MixtureScorer", "MixtureFit", "fit_mixture_weights", "check_weights", "WEIGHT_SUM_TOL"]
