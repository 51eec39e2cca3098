"""The two networks: a word-level LSTM LM and a causal Transformer LM, with one forward signature.

Both map token ids to next-token logits and carry a recurrent *state* between calls::

    logits, state = model(tokens, state)     # tokens (B, T) int64 -> logits (B, T, V)

- LSTM: the state is ``(h, c)``, each (L, B, D).
- Transformer: the state is the key/value cache, one ``(k, v)`` pair per block, each
  (B, H, P, D/H) for a prefix of P positions; new positions attend to the cache and to
  themselves causally, so feeding a sentence in pieces equals feeding it at once.

``state=None`` starts a sentence (before ``<s>``). ``stack_states`` / ``unstack_state`` turn a
list of single-sentence states (B = 1) into one batched state and back: that is all a scorer
needs to run many hypotheses in one call, without branching on the architecture.

Input and output embeddings are tied (Press & Wolf 2017, "Using the Output Embedding to Improve
Language Models"; Inan et al. 2017). ``logit_mask`` (V,) adds -inf to the tokens the model never
predicts (``<s>`` always; ``<unk>`` under a closed vocabulary), in training and scoring alike.
"""

from __future__ import annotations

import contextlib
import math
from typing import Iterator, Sequence

import torch
import torch.nn.functional as F
from torch import nn

from motionlm.lm.neural.config import NeuralConfig

LSTMState = tuple[torch.Tensor, torch.Tensor]
KVState = tuple[tuple[torch.Tensor, torch.Tensor], ...]


class LSTMLM(nn.Module):
    """Embedding -> dropout -> L-layer LSTM -> dropout -> tied linear decoder."""

    def __init__(self, vocab_size: int, config: NeuralConfig, logit_mask: torch.Tensor) -> None:
        super().__init__()
        d = config.d_model
        self.n_layers = config.n_layers
        self.d_model = d
        self.embedding = nn.Embedding(vocab_size, d)
        self.dropout = nn.Dropout(config.dropout)
        self.lstm = nn.LSTM(d, d, config.n_layers, batch_first=True,
                            dropout=config.dropout if config.n_layers > 1 else 0.0)
        self.decoder = nn.Linear(d, vocab_size)
        self.decoder.weight = self.embedding.weight  # tied embeddings
        self.register_buffer("logit_mask", logit_mask.clone())
        nn.init.uniform_(self.embedding.weight, -0.1, 0.1)
        nn.init.zeros_(self.decoder.bias)

    def initial_state(self, batch_size: int) -> LSTMState:
        w = self.embedding.weight
        zeros = w.new_zeros(self.n_layers, batch_size, self.d_model)
        return zeros, zeros.clone()

    def forward(self, tokens: torch.Tensor, state: LSTMState | None = None) -> tuple[torch.Tensor, LSTMState]:
        """tokens (B, T) -> logits (B, T, V) and the state after the last position."""
        if state is None:
            state = self.initial_state(tokens.shape[0])
        x = self.dropout(self.embedding(tokens))  # (B, T, D)
        if x.device.type == "cpu" and torch.is_autocast_enabled("cpu"):
            # torch's CPU LSTM kernel has no bfloat16 path: the recurrence stays float32 under autocast
            with torch.autocast("cpu", enabled=False):
                out, new_state = self.lstm(x.float(), tuple(s.float() for s in state))
        else:
            out, new_state = self.lstm(x, state)  # (B, T, D)
        logits = self.decoder(self.dropout(out)) + self.logit_mask  # (B, T, V)
        return logits, new_state

    @staticmethod
    def stack_states(states: Sequence[LSTMState]) -> LSTMState:
        return torch.cat([s[0] for s in states], dim=1), torch.cat([s[1] for s in states], dim=1)

    @staticmethod
    def unstack_state(state: LSTMState) -> list[LSTMState]:
        h, c = state
        return [(h[:, i:i + 1].clone(), c[:, i:i + 1].clone()) for i in range(h.shape[1])]


def sinusoidal_positions(start: int, length: int, d_model: int, *, like: torch.Tensor) -> torch.Tensor:
    """(length, D) sinusoidal encodings of absolute positions start..start+length-1 (Vaswani 2017).

    Computed on the fly, so there is no maximum sentence length.
    """
    pos = torch.arange(start, start + length, dtype=like.dtype, device=like.device).unsqueeze(1)  # (T, 1)
    i = torch.arange(0, d_model, 2, dtype=like.dtype, device=like.device)  # (D/2,)
    angle = pos * torch.exp(-math.log(10000.0) * i / d_model)  # (T, D/2)
    pe = like.new_zeros(length, d_model)
    pe[:, 0::2] = torch.sin(angle)
    pe[:, 1::2] = torch.cos(angle[:, : d_model // 2])
    return pe


class CausalSelfAttention(nn.Module):
    """Multi-head self-attention over a key/value cache plus the new positions, causally masked."""

    def __init__(self, config: NeuralConfig) -> None:
        super().__init__()
        self.n_heads = config.n_heads
        self.qkv = nn.Linear(config.d_model, 3 * config.d_model)
        self.proj = nn.Linear(config.d_model, config.d_model)
        self.attn_dropout_p = config.dropout
        self.resid_dropout = nn.Dropout(config.dropout)

    def forward(self, x: torch.Tensor, past: tuple[torch.Tensor, torch.Tensor]) -> tuple[torch.Tensor, tuple]:
        b, t, d = x.shape
        hs = d // self.n_heads
        q, k, v = self.qkv(x).split(d, dim=2)
        q = q.view(b, t, self.n_heads, hs).transpose(1, 2)  # (B, H, T, hs)
        k = torch.cat([past[0], k.view(b, t, self.n_heads, hs).transpose(1, 2)], dim=2)  # (B, H, P+T, hs)
        v = torch.cat([past[1], v.view(b, t, self.n_heads, hs).transpose(1, 2)], dim=2)
        p = past[0].shape[2]
        # query i (absolute position p+i) sees keys 0..p+i
        allowed = torch.ones(t, p + t, dtype=torch.bool, device=x.device).tril(diagonal=p)  # (T, P+T)
        y = F.scaled_dot_product_attention(q, k, v, attn_mask=allowed,
                                           dropout_p=self.attn_dropout_p if self.training else 0.0)
        y = y.transpose(1, 2).contiguous().view(b, t, d)  # (B, T, D)
        return self.resid_dropout(self.proj(y)), (k, v)


class Block(nn.Module):
    """Pre-LayerNorm Transformer block (as GPT-2 and nanoGPT)."""

    def __init__(self, config: NeuralConfig) -> None:
        super().__init__()
        self.ln_1 = nn.LayerNorm(config.d_model)
        self.attn = CausalSelfAttention(config)
        self.ln_2 = nn.LayerNorm(config.d_model)
        self.mlp = nn.Sequential(
            nn.Linear(config.d_model, config.d_ff), nn.GELU(), nn.Linear(config.d_ff, config.d_model),
            nn.Dropout(config.dropout),
        )

    def forward(self, x: torch.Tensor, past: tuple[torch.Tensor, torch.Tensor]) -> tuple[torch.Tensor, tuple]:
        a, kv = self.attn(self.ln_1(x), past)
        x = x + a
        return x + self.mlp(self.ln_2(x)), kv


class TransformerLM(nn.Module):
    """Token embedding * sqrt(D) + sinusoidal positions -> N causal blocks -> LayerNorm -> tied head."""

    def __init__(self, vocab_size: int, config: NeuralConfig, logit_mask: torch.Tensor) -> None:
        super().__init__()
        self.d_model = config.d_model
        self.n_heads = config.n_heads
        self.embedding = nn.Embedding(vocab_size, config.d_model)
        self.dropout = nn.Dropout(config.dropout)
        self.blocks = nn.ModuleList(Block(config) for _ in range(config.n_layers))
        self.ln_f = nn.LayerNorm(config.d_model)
        self.decoder = nn.Linear(config.d_model, vocab_size)
        self.decoder.weight = self.embedding.weight  # tied embeddings
        self.register_buffer("logit_mask", logit_mask.clone())
        nn.init.normal_(self.embedding.weight, std=config.d_model ** -0.5)
        nn.init.zeros_(self.decoder.bias)

    def initial_state(self, batch_size: int) -> KVState:
        w = self.embedding.weight
        empty = w.new_zeros(batch_size, self.n_heads, 0, self.d_model // self.n_heads)
        return tuple((empty, empty) for _ in self.blocks)

    def forward(self, tokens: torch.Tensor, state: KVState | None = None) -> tuple[torch.Tensor, KVState]:
        """tokens (B, T) -> logits (B, T, V) and the key/value cache extended by the T positions."""
        b, t = tokens.shape
        if state is None:
            state = self.initial_state(b)
        start = state[0][0].shape[2] if state else 0
        x = self.embedding(tokens) * math.sqrt(self.d_model)  # (B, T, D)
        x = self.dropout(x + sinusoidal_positions(start, t, self.d_model, like=x))
        new_state = []
        for block, past in zip(self.blocks, state):
            x, kv = block(x, past)
            new_state.append(kv)
        logits = self.decoder(self.ln_f(x)) + self.logit_mask  # (B, T, V)
        return logits, tuple(new_state)

    @staticmethod
    def stack_states(states: Sequence[KVState]) -> KVState:
        """Batch single-sentence caches; they must cover prefixes of equal length."""
        n_blocks = len(states[0])
        return tuple(
            (torch.cat([s[i][0] for s in states], dim=0), torch.cat([s[i][1] for s in states], dim=0))
            for i in range(n_blocks)
        )

    @staticmethod
    def unstack_state(state: KVState) -> list[KVState]:
        b = state[0][0].shape[0]
        return [tuple((k[j:j + 1].clone(), v[j:j + 1].clone()) for k, v in state) for j in range(b)]


_ARCHITECTURES: dict[str, type[nn.Module]] = {"lstm": LSTMLM, "transformer": TransformerLM}


def build_model(config: NeuralConfig, vocab_size: int, logit_mask: torch.Tensor) -> nn.Module:
    """The network ``config.kind`` names. Its initial weights come from torch's global generator:
    seed it (``torch.manual_seed``) or run inside ``torch.random.fork_rng`` first."""
    return _ARCHITECTURES[config.kind](vocab_size, config, logit_mask)


def resolve_device(name: str) -> torch.device:
    """``model.device`` as a torch device: auto -> cuda when torch sees a GPU, else cpu. Asking for
    CUDA where there is none raises ConfigError (never a silent fall-back to the CPU)."""
    from motionlm.errors import ConfigError

    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    if name.startswith("cuda"):
        if not torch.cuda.is_available():
            raise ConfigError(f"model.device={name}: torch sees no CUDA device (torch.cuda.is_available() is False: "
                              "no GPU, or a CPU build of torch); use model.device=auto or cpu")
        index = int(name[5:]) if name.startswith("cuda:") else 0
        if index >= torch.cuda.device_count():
            raise ConfigError(f"model.device={name}: only {torch.cuda.device_count()} CUDA device(s)")
    return torch.device(name)


@contextlib.contextmanager
def torch_threads(num_threads: int) -> Iterator[None]:
    """Run with ``num_threads`` torch threads (0: leave the setting as is), restoring the caller's
    setting afterwards: tiny networks are fastest on one, and more threads contend on a shared machine."""
    previous = torch.get_num_threads()
    if num_threads and previous != num_threads:
        torch.set_num_threads(num_threads)
    try:
        yield
    finally:
        if torch.get_num_threads() != previous:
            torch.set_num_threads(previous)
