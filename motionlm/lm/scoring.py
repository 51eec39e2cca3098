"""The Scorer protocol every model implements, and the one perplexity function they all share.

Every score is a log10 probability. A *state* is a small hashable value: for an n-gram model the
shortest context that determines all future probabilities (so a planner can merge equal
hypotheses, as KenLM minimises its State); for a neural model a key into a cache of hidden states.

Perplexity follows SRILM's ``ngram -ppl`` rules (shared/docs/srilm-compat.md, section 7):
- each sentence is ``<s> w1 ... wn </s>``; every word and ``</s>`` is scored, never ``<s>``;
- a word outside the vocabulary is mapped to ``<unk>``; if the model gives ``<unk>`` no
  probability (closed vocabulary) it is an OOV: counted, excluded, and the model advances with
  ``<unk>`` (for an n-gram that cuts the history, as SRILM does);
- a known word with probability 0 is a zeroprob: counted and excluded;
- ppl = 10^(-L / (W - O - Z + S)), ppl1 = 10^(-L / (W - O - Z)), W counting OOVs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Hashable, Iterable, Protocol, Sequence, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from motionlm.errors import UnknownTokenError
from motionlm.lm import _kernels

BOS = "<s>"
EOS = "</s>"
UNK = "<unk>"
LN_10 = math.log(10.0)


def nll_nats_to_log10_prob(nll_nats: float) -> float:
    """A negative log-likelihood in nats as a log10 probability."""
    return -nll_nats / LN_10


class Vocabulary:
    """An ordered, immutable token list with ``<s>``, ``</s>`` and ``<unk>`` always present.

    Ids are positions in ``tokens``. Construct with the model's own order; ``Vocabulary.build``
    gives the canonical order (specials first, then the words sorted).
    """

    __slots__ = ("tokens", "_index")

    def __init__(self, tokens: Iterable[str]) -> None:
        toks = tuple(tokens)
        if len(set(toks)) != len(toks):
            dup = sorted({t for t in toks if toks.count(t) > 1})
            raise ValueError(f"Vocabulary: duplicate tokens {dup[:5]}")
        missing = [t for t in (BOS, EOS, UNK) if t not in toks]
        if missing:
            toks = toks + tuple(missing)
        self.tokens: tuple[str, ...] = toks
        self._index = {t: i for i, t in enumerate(toks)}

    @classmethod
    def build(cls, words: Iterable[str]) -> "Vocabulary":
        specials = (BOS, EOS, UNK)
        return cls(specials + tuple(sorted(set(words) - set(specials))))

    def __len__(self) -> int:
        return len(self.tokens)

    def __contains__(self, token: object) -> bool:
        return token in self._index

    def __iter__(self):
        return iter(self.tokens)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Vocabulary) and other.tokens == self.tokens

    def __hash__(self) -> int:
        return hash(self.tokens)

    def __repr__(self) -> str:
        return f"Vocabulary({len(self)} tokens)"

    def id(self, token: str) -> int:
        try:
            return self._index[token]
        except KeyError:
            raise UnknownTokenError(f"token {token!r} is not in the vocabulary of {len(self)} tokens") from None

    def get(self, token: str, default: int | None = None) -> int | None:
        return self._index.get(token, default)

    def token(self, token_id: int) -> str:
        return self.tokens[token_id]

    @property
    def bos_id(self) -> int:
        return self._index[BOS]

    @property
    def eos_id(self) -> int:
        return self._index[EOS]

    @property
    def unk_id(self) -> int:
        return self._index[UNK]

    @property
    def words(self) -> tuple[str, ...]:
        """The tokens without ``<s>``, ``</s>`` and ``<unk>``."""
        return tuple(t for t in self.tokens if t not in (BOS, EOS, UNK))


@runtime_checkable
class Scorer(Protocol):
    """Incremental sequence model. Every score is a log10 probability.

    vocab: the tokens it predicts (``</s>`` included; ``<s>`` is present but always -inf).
    initial_state(): the state after ``<s>``.
    logprobs(states): (B, V) float64 array, log10 P(next | state) for every token id.
    advance(state, token_id): the state after ``token_id``; hashable.

    Optional vectorised hook: ``flat_log10_probs(ids, lengths)`` scores many whole sentences
    (concatenated ids, each sentence ending in ``</s>``) in one call with exactly the values
    ``logprobs``/``advance`` give; ``perplexity`` uses it when present (n-gram and neural models
    both provide it, and their tests check it against the step-by-step path).

    Optional query hooks (``NgramLM`` provides them; check with ``getattr``): ``logprob(state,
    token_id) -> float``, one entry of ``logprobs([state])`` without computing a row, and
    ``logprobs(states, candidates=ids) -> (B, C)``, only the columns of those C token ids (the
    same values as ``logprobs(states)[:, ids]``) at O(B x C) cost: what a planner that knows a
    state's possible successors asks for.
    """

    vocab: Vocabulary

    def initial_state(self) -> Hashable: ...

    def logprobs(self, states: Sequence[Hashable]) -> NDArray[np.float64]: ...

    def advance(self, state: Hashable, token: int) -> Hashable: ...


def score(scorer: Scorer, state: Hashable, token: int) -> tuple[float, Hashable]:
    """(log10 P(token | state), new state): the convenience step derived from the protocol."""
    return float(scorer.logprobs([state])[0, token]), scorer.advance(state, token)


def sequence_log10_prob(scorer: Scorer, tokens: Sequence[str]) -> float:
    """log10 p(tokens </s> | <s>), tokens given as strings without ``<s>``/``</s>``.

    Good: sequence_log10_prob(lm, ["LFRF_1", "LF_1"])
    Bad:  sequence_log10_prob(lm, ["<s>", "LFRF_1"])   # would predict <s>: -inf
    """
    vocab = scorer.vocab
    state = scorer.initial_state()
    total = 0.0
    for tok in list(tokens) + [EOS]:
        lp, state = score(scorer, state, vocab.id(tok))
        total += lp
    return total


@dataclass(frozen=True, slots=True)
class TokenScore:
    """One scored position of ``perplexity(..., per_token=True)``."""

    sentence: int
    word: str  # the text word ("</s>" at the end)
    log10_prob: float  # -inf for OOVs and zeroprobs
    kind: str  # "ok" | "oov" | "zeroprob"


@dataclass(frozen=True)
class PerplexityResult:
    """SRILM's ``-ppl`` summary. Add two results to pool them (sums of every count and logprob)."""

    sentences: int
    words: int
    oovs: int
    zeroprobs: int
    logprob: float
    tokens: tuple[TokenScore, ...] | None = field(default=None, compare=False, repr=False)

    @property
    def denominator(self) -> int:
        """Scored events for ppl: W - O - Z + S."""
        return self.words - self.oovs - self.zeroprobs + self.sentences

    @property
    def ppl(self) -> float:
        den = self.denominator
        return float("nan") if den <= 0 else 10.0 ** (-self.logprob / den)

    @property
    def ppl1(self) -> float:
        den = self.words - self.oovs - self.zeroprobs
        return float("nan") if den <= 0 else 10.0 ** (-self.logprob / den)

    def __add__(self, other: "PerplexityResult") -> "PerplexityResult":
        return PerplexityResult(
            self.sentences + other.sentences, self.words + other.words, self.oovs + other.oovs,
            self.zeroprobs + other.zeroprobs, self.logprob + other.logprob,
        )

    def to_dict(self) -> dict:
        return {
            "sentences": self.sentences, "words": self.words, "oovs": self.oovs,
            "zeroprobs": self.zeroprobs, "logprob": self.logprob, "ppl": self.ppl, "ppl1": self.ppl1,
        }

    def srilm_summary(self, file_name: str) -> str:
        """The summary lines ``ngram -ppl`` prints (7 significant digits), as TextStats prints them:
        a ppl or ppl1 whose denominator is not positive is ``undefined``, and with no sentences and
        no words only the first line is printed."""
        head = f"file {file_name}: {self.sentences} sentences, {self.words} words, {self.oovs} OOVs"
        if self.words + self.sentences <= 0:
            return head
        ppl = _g7(self.ppl) if self.denominator > 0 else "undefined"
        ppl1 = _g7(self.ppl1) if self.denominator - self.sentences > 0 else "undefined"
        return f"{head}\n{self.zeroprobs} zeroprobs, logprob= {_g7(self.logprob)} ppl= {ppl} ppl1= {ppl1}"


def _g7(x: float) -> str:
    if math.isinf(x):
        return "-inf" if x < 0 else "inf"
    if math.isnan(x):
        return "nan"
    return f"{x:.7g}"


def perplexity(
    scorer: Scorer,
    sentences: Iterable[Sequence[str]],
    *,
    per_token: bool = False,
    batch_size: int = 256,
) -> PerplexityResult:
    """SRILM-rule perplexity of ``sentences`` (each a sequence of word strings, no ``<s>``/``</s>``).

    Sentences are scored in lockstep batches, one ``logprobs`` call per position, so neural
    models run batched. The log probabilities are summed in double, as SRILM does.
    """
    vocab = scorer.vocab
    unk_id = vocab.unk_id
    sents = [s if type(s) is list else list(s) for s in sentences]  # lists are read, never changed: not copied
    n_words = sum(map(len, sents))
    fast = getattr(scorer, "flat_log10_probs", None)
    if fast is not None:  # vectorised models (n-grams) score whole sentences at once; same rules
        return _perplexity_from_sentence_scores(scorer, sents, n_words, per_token)
    n_oov = n_zero = 0
    total = 0.0
    records: list[TokenScore] = []
    for start in range(0, len(sents), batch_size):
        chunk = sents[start:start + batch_size]
        # ids with EOS appended; words not in the vocabulary map to <unk>
        ids = [[vocab.get(w, unk_id) for w in s] + [vocab.eos_id] for s in chunk]
        words = [s + [EOS] for s in chunk]
        states: list[Hashable] = [scorer.initial_state() for _ in chunk]
        length = max((len(x) for x in ids), default=0)
        for pos in range(length):
            active = [i for i in range(len(chunk)) if pos < len(ids[i])]
            rows = scorer.logprobs([states[i] for i in active])
            for row, i in zip(rows, active):
                tok = ids[i][pos]
                lp = float(row[tok])
                if math.isfinite(lp):
                    kind = "ok"
                    total += lp
                elif tok == unk_id and words[i][pos] != EOS:
                    kind = "oov"
                    n_oov += 1
                else:
                    kind = "zeroprob"
                    n_zero += 1
                if per_token:
                    records.append(TokenScore(start + i, words[i][pos], lp, kind))
                if pos + 1 < len(ids[i]):
                    states[i] = scorer.advance(states[i], tok)
    if per_token:
        records.sort(key=lambda r: r.sentence)  # stable: keeps positions in order within a sentence
    return PerplexityResult(
        sentences=len(sents), words=n_words, oovs=n_oov, zeroprobs=n_zero, logprob=total,
        tokens=tuple(records) if per_token else None,
    )


def _exact_sum(x: np.ndarray) -> float:
    """math.fsum(x) (the correctly rounded exact sum) for a float64 array, vectorised when every
    value is a float32 (n-gram scores are): x = m * 2^e with m * 2^24 an integer, so the sums of
    m * 2^24 per exponent are exact in float64 (fewer than 2^29 values), and fsum over those few
    exactly scaled partial sums rounds the same exact total. Anything else (and a zero total,
    whose sign fsum decides) goes to math.fsum itself."""
    if 0 < len(x) < (1 << 29) and np.array_equal(x.astype(np.float32), x):
        mant, expo = np.frexp(x)
        emin = int(expo.min())
        part = np.bincount(expo - emin, weights=mant * 16777216.0)
        total = math.fsum(np.ldexp(part, np.arange(len(part)) + (emin - 24)).tolist())
        if total != 0.0:
            return total
    return math.fsum(x.tolist())


def _perplexity_from_sentence_scores(scorer, sents: list[list[str]], n_words: int, per_token: bool) -> PerplexityResult:
    """perplexity() for a scorer with ``flat_log10_probs(ids, lengths) -> log10 probs``: the
    concatenated token ids of all sentences (each ending in ``</s>``) scored in one call, with
    the values logprobs/advance would give. The SRILM rules below are those of perplexity()."""
    vocab = scorer.vocab
    unk_id, eos_id = vocab.unk_id, vocab.eos_id
    lengths = np.fromiter(map(len, sents), dtype=np.int64, count=len(sents)) + 1
    ends = np.cumsum(lengths)
    tok = np.empty(int(ends[-1]) if len(ends) else 0, dtype=np.int64)  # each sentence's ids, then </s>
    _kernels.encode(sents, vocab._index, unk_id, eos_id, tok)  # noqa: SLF001 - unknown words are <unk>
    is_word = np.ones(len(tok), dtype=bool)
    is_word[ends - 1] = False
    flat = np.asarray(scorer.flat_log10_probs(tok, lengths), dtype=np.float64)
    finite = np.isfinite(flat)
    oov = ~finite & (tok == unk_id) & is_word
    zero = ~finite & ~oov
    total = _exact_sum(flat[finite])
    records = None
    if per_token:
        kinds = np.where(finite, "ok", np.where(oov, "oov", "zeroprob"))
        recs = []
        i = 0
        for si, s in enumerate(sents):
            for w in s + [EOS]:
                recs.append(TokenScore(si, w, float(flat[i]), str(kinds[i])))
                i += 1
        records = tuple(recs)
    return PerplexityResult(
        sentences=len(sents), words=n_words, oovs=int(oov.sum()), zeroprobs=int(zero.sum()), logprob=total,
        tokens=records,
    )
