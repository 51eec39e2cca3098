r"""NeuralScorer: the Scorer protocol over an LSTM or Transformer LM, with a cache of prefixes.

A state is the tuple of token ids consumed after ``<s>`` (``()`` is the initial state). It is
small, hashable and exact: two hypotheses with the same prefix are the same state, so a planner
can merge them. Behind each state the scorer keeps, once computed, the network state after
that prefix (LSTM ``(h, c)`` or the Transformer's key/value cache) and its log10 row::

    ()  --LFRF_1-->  (7,)  --LF_2-->  (7, 12)        cache[(7, 12)] = (net state, log10 row)
                       \--RF_1-->  (7, 30)

``logprobs`` computes the missing states level by level, one batched network step per prefix
length, each from its parent's cached state: a prefix is never recomputed. The network runs in
float64 by default so that step-by-step scores equal one full forward pass to ~1e-12.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from typing import Any, Hashable, Sequence

import numpy as np
import torch
from numpy.typing import NDArray

from motionlm.errors import UnknownTokenError
from motionlm.lm.neural.config import NeuralConfig
from motionlm.lm.neural.model import torch_threads
from motionlm.lm.scoring import LN_10, Vocabulary


@dataclass(frozen=True, slots=True, eq=False)
class _Entry:
    net_state: Any  # the network state after the prefix, batch size 1
    log10_row: NDArray[np.float64]  # (V,) log10 P(next | prefix), read-only
    nbytes: int


def _nbytes(obj: Any) -> int:
    if isinstance(obj, torch.Tensor):
        return obj.numel() * obj.element_size()
    if isinstance(obj, (tuple, list)):
        return sum(_nbytes(x) for x in obj)
    return 0


class NeuralScorer:
    """Scorer over a trained neural LM. Every score is a log10 probability.

    vocab: the training vocabulary (``<s>`` -inf always; ``<unk>`` -inf unless open_vocab).
    model: LSTMLM or TransformerLM; a private copy in ``dtype``, in eval mode, is used.
    max_batch: most prefixes per network call.
    max_cache_mb: bound on the cached network states (a Transformer's cache of a prefix grows with
        its length). Past it the oldest prefixes are dropped (first in, first out); a dropped
        prefix that is needed again is recomputed from its nearest cached ancestor, so results
        never change, only the work done.
    train_result: the TrainResult when built by ``fit_from_config`` (None when loaded).
    fit_summary: how it was trained, for a CV fold's entry in metrics.json (None when loaded).
    """

    train_result = None

    @property
    def fit_summary(self) -> dict | None:
        """best_epoch, epochs_run, best_val_ppl and train_seconds of ``train_result`` (None when loaded)."""
        if self.train_result is None:
            return None
        m = self.train_result.metrics()
        return {k: m[k] for k in ("best_epoch", "epochs_run", "best_val_ppl", "train_seconds")}

    def __init__(self, model: torch.nn.Module, vocab: Vocabulary, config: NeuralConfig, *,
                 dtype: torch.dtype = torch.float64, max_batch: int = 256, max_cache_mb: float = 512.0) -> None:
        self.vocab = vocab
        self.config = config
        self.dtype = dtype
        self.max_batch = max_batch
        self.model = copy.deepcopy(model).to(dtype=dtype).eval()
        self.device = next(self.model.parameters()).device
        self.max_cache_mb = max_cache_mb
        self._cache: dict[tuple[int, ...], _Entry] = {}
        self._cache_bytes = 0
        self.n_network_calls = 0  # batched steps run so far (for tests and benchmarks)
        self.n_positions_computed = 0  # prefixes computed so far

    # ---- the Scorer protocol ----------------------------------------------------------------
    def initial_state(self) -> tuple[int, ...]:
        return ()

    def advance(self, state: Hashable, token: int) -> tuple[int, ...]:
        """The state after ``token``. Lazy: nothing runs until ``logprobs`` needs the state."""
        tok = int(token)
        if not 0 <= tok < len(self.vocab) or tok == self.vocab.bos_id:
            raise UnknownTokenError(
                f"advance: token id {token!r} is not a predictable id of this {len(self.vocab)}-token "
                f"vocabulary (<s> = {self.vocab.bos_id} is context only)")
        return self._check_state(state) + (tok,)

    def logprobs(self, states: Sequence[Hashable]) -> NDArray[np.float64]:
        """(B, V) float64 log10 P(next | state) for each state."""
        keys = [self._check_state(s) for s in states]
        self._compute_missing(keys)
        if not keys:
            return np.zeros((0, len(self.vocab)))
        rows = np.stack([self._cache[k].log10_row for k in keys])
        self._evict()
        return rows

    # ---- full-sequence scoring (the reference the step-by-step path must match) -------------
    @torch.no_grad()
    def sentence_log10_probs(self, sentences: Sequence[Sequence[int]]) -> list[NDArray[np.float64]]:
        """log10 P of every id of each sequence given ``<s>`` and the ids before it, ONE forward
        pass per batch of sentences (``motionlm.lm.scoring.perplexity`` uses it when present).

        sentences: token ids, ``</s>`` last, no ``<s>``. Returns, per sentence, (n,) log10 probs,
        equal to the step-by-step ``logprobs``/``advance`` scores (tests: within 1e-12).
        Good: scorer.sentence_log10_probs([[7, 3, scorer.vocab.eos_id]])
        Bad:  scorer.sentence_log10_probs([[scorer.vocab.bos_id, 7, 3]])   # would predict <s>: -inf
        """
        out: list[NDArray[np.float64]] = []
        bos, eos = self.vocab.bos_id, self.vocab.eos_id
        with self._threads():
            for start in range(0, len(sentences), self.max_batch):
                chunk = [list(map(int, s)) for s in sentences[start:start + self.max_batch]]
                length = max(max(len(s) for s in chunk), 1)
                inputs = torch.full((len(chunk), length), eos, dtype=torch.long)  # (B, T), padded at the end
                targets = torch.full((len(chunk), length), eos, dtype=torch.long)
                for i, s in enumerate(chunk):
                    if s:
                        inputs[i, : len(s)] = torch.tensor([bos] + s[:-1], dtype=torch.long)
                        targets[i, : len(s)] = torch.tensor(s, dtype=torch.long)
                logits, _ = self.model(inputs.to(self.device))  # (B, T, V)
                log10 = (torch.log_softmax(logits, dim=-1) / LN_10).gather(2, targets.to(self.device).unsqueeze(2)).squeeze(2)
                log10 = log10.to(torch.float64).cpu()
                for i, s in enumerate(chunk):
                    out.append(log10[i, : len(s)].numpy().copy())
        return out

    def flat_log10_probs(self, flat: NDArray[np.int64], lengths: NDArray[np.int64]) -> NDArray[np.float64]:
        """:meth:`sentence_log10_probs` on the concatenated ids of all sentences (each ending in
        ``</s>``): the optional vectorised hook ``motionlm.lm.scoring.perplexity`` uses."""
        if len(lengths) == 0:
            return np.zeros(0)
        parts = np.split(np.asarray(flat, dtype=np.int64), np.cumsum(lengths)[:-1])
        return np.concatenate(self.sentence_log10_probs([p.tolist() for p in parts]))

    def batch_log10_prob(self, sentences: Sequence[Sequence[int]]) -> NDArray[np.float64]:
        """(B,) log10 p(tokens </s> | <s>) of each id sequence (without ``</s>``), by full forward passes."""
        eos = self.vocab.eos_id
        return np.array([float(r.sum()) for r in self.sentence_log10_probs([[*s, eos] for s in sentences])])

    # ---- cache ------------------------------------------------------------------------------
    @property
    def cache_size(self) -> int:
        return len(self._cache)

    @property
    def cache_mb(self) -> float:
        return self._cache_bytes / 2**20

    def clear_cache(self) -> None:
        """Drop every cached prefix."""
        self._cache.clear()
        self._cache_bytes = 0

    def _evict(self) -> None:
        limit = self.max_cache_mb * 2**20
        while self._cache_bytes > limit and self._cache:
            oldest = next(iter(self._cache))
            self._cache_bytes -= self._cache.pop(oldest).nbytes

    def _check_state(self, state: Hashable) -> tuple[int, ...]:
        if not isinstance(state, tuple):
            raise TypeError(f"NeuralScorer: a state is the tuple initial_state()/advance() returned, got {type(state).__name__}")
        return state

    @torch.no_grad()
    def _compute_missing(self, keys: Sequence[tuple[int, ...]]) -> None:
        todo: set[tuple[int, ...]] = set()
        for key in keys:
            p = key
            while p not in self._cache and p not in todo:
                todo.add(p)
                if not p:
                    break
                p = p[:-1]
        if not todo:
            return
        with self._threads():
            self._compute_levels(todo)

    def _threads(self):
        """Run with ``config.num_threads`` torch threads (see ``model.torch_threads``)."""
        return torch_threads(self.config.num_threads)

    def _compute_levels(self, todo: set[tuple[int, ...]]) -> None:
        by_length: dict[int, list[tuple[int, ...]]] = {}
        for p in todo:
            by_length.setdefault(len(p), []).append(p)
        for length in sorted(by_length):
            group = sorted(by_length[length])  # deterministic batch composition
            for start in range(0, len(group), self.max_batch):
                self._step(group[start:start + self.max_batch], length)

    def _step(self, prefixes: list[tuple[int, ...]], length: int) -> None:
        """One batched network step: each prefix = its parent's cached state + its last token."""
        if length == 0:
            parent_state = None
            last = [self.vocab.bos_id] * len(prefixes)
        else:
            parent_state = self.model.stack_states([self._cache[p[:-1]].net_state for p in prefixes])
            last = [p[-1] for p in prefixes]
        tokens = torch.tensor(last, dtype=torch.long, device=self.device).unsqueeze(1)  # (B, 1)
        if parent_state is None:
            parent_state = self.model.initial_state(len(prefixes))
        logits, new_state = self.model(tokens, parent_state)  # (B, 1, V)
        rows = (torch.log_softmax(logits[:, -1], dim=-1) / LN_10).to(torch.float64).cpu().numpy()  # (B, V)
        for p, net_state, row in zip(prefixes, self.model.unstack_state(new_state), rows):
            row = row.copy()
            row.flags.writeable = False
            entry = _Entry(net_state, row, _nbytes(net_state) + row.nbytes)
            self._cache[p] = entry
            self._cache_bytes += entry.nbytes
        self.n_network_calls += 1
        self.n_positions_computed += len(prefixes)
