"""The typed model configurations: one frozen dataclass per model kind, the schema of
``conf/model/<kind>.yaml`` (Hydra structured configs) and the defaults of
:mod:`motionlm.lm.factory`.

- :class:`NgramConfig`: ``kind: ngram``, an n-gram model estimated as SRILM's ngram-count does.
- :class:`~motionlm.lm.neural.config.LSTMConfig` and :class:`~motionlm.lm.neural.config.TransformerConfig`:
  the neural pose LMs.
- :class:`MixtureConfig`: ``kind: mixture``, a linear mixture of any of them.

:func:`model_config` builds the right one from a mapping by its ``kind``. A wrong type or an
unknown key raises ConfigError naming the key, and so does an out-of-range value
(:mod:`motionlm._config`).

Every kind has ``from_run``: a run directory (train, sweep job or reproduce) whose saved
full-corpus model the planner loads (:func:`motionlm.lm.factory.load_run_model`). In a mixture's
component it means "take that run's model configuration".
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping

from motionlm._config import build
from motionlm.errors import ConfigError
from motionlm.lm.neural.config import LSTMConfig, NeuralConfig, TransformerConfig


@dataclass(frozen=True, kw_only=True)
class NgramConfig:
    """An n-gram model (conf/model/ngram.yaml).

    order: 1..9 (the paper's Table II: 2..6). smoothing: gt (Good-Turing/Katz) | wb (Witten-Bell)
    | kn (modified Kneser-Ney) | ukn (original KN) | cdiscount (absolute discounting, constant
    ``cdiscount`` in [0, 1]) | addsmooth (additive, delta ``addsmooth``). interpolate: -interpolate.
    cutoffs: 'default' (SRILM's gtNmin: singleton >= 3-grams dropped) | 'none' | {order: min count}.
    unk: open vocabulary (-unk). arpa: load this ARPA file instead of estimating.
    """

    kind: str = "ngram"
    order: int = 5
    smoothing: str = "wb"
    interpolate: bool = False
    cutoffs: Any = "default"
    cdiscount: float = 0.5
    addsmooth: float = 1.0
    unk: bool = False
    arpa: str | None = None
    from_run: str | None = None

    def __post_init__(self) -> None:
        from motionlm.lm.ngram.estimation import resolve_specs

        if self.kind != "ngram":
            raise ConfigError(f"model.kind: an n-gram configuration has kind 'ngram', got {self.kind!r}")
        if isinstance(self.cutoffs, Mapping):
            object.__setattr__(self, "cutoffs", {int(k): v for k, v in self.cutoffs.items()})
        try:
            resolve_specs(self.order, self.smoothing, self.interpolate, self.cutoffs, None, self.cdiscount, self.addsmooth)
        except ConfigError as exc:
            raise ConfigError(f"model: {exc}") from None


@dataclass(frozen=True, kw_only=True)
class MixtureConfig:
    """A linear mixture P(w|h) = sum_i weight_i P_i(w|h) (conf/model/mixture.yaml).

    components: name -> a model configuration of any kind but mixture (or ``{from_run: DIR}``).
    weights: 'em' (fitted by EM on every ``heldout_every``-th training sentence, the components
    refitted without them, until the mean log10 likelihood per token changes less than ``em_tol``
    or ``em_max_iter`` iterations) or {component: weight} summing to 1.
    """

    kind: str = "mixture"
    components: dict[str, Any] = field(default_factory=dict)
    weights: Any = "em"
    heldout_every: int = 5
    em_tol: float = 1e-6
    em_max_iter: int = 200
    from_run: str | None = None

    def __post_init__(self) -> None:
        if self.kind != "mixture":
            raise ConfigError(f"model.kind: a mixture configuration has kind 'mixture', got {self.kind!r}")
        if self.heldout_every < 2:
            raise ConfigError(f"model.heldout_every={self.heldout_every}: expected an integer >= 2 "
                              "(every k-th training sentence is held out)")
        if not self.em_tol > 0 or self.em_max_iter < 1:
            raise ConfigError(f"model.em_tol must be > 0 and model.em_max_iter >= 1, got {self.em_tol} and {self.em_max_iter}")
        if not isinstance(self.weights, (str, Mapping, list, tuple)) or (isinstance(self.weights, str) and self.weights != "em"):
            raise ConfigError(f"model.weights={self.weights!r}: expected 'em' or a mapping {{component: weight}}")


#: kind -> the dataclass of its configuration
MODEL_CONFIGS: dict[str, type] = {"ngram": NgramConfig, "lstm": LSTMConfig, "transformer": TransformerConfig,
                                  "mixture": MixtureConfig}


def model_config(cfg: Mapping | Any, *, where: str = "model") -> Any:
    """The typed configuration of a model mapping, chosen by its ``kind`` (keys absent take the
    kind's defaults); a configuration already typed is returned as it is."""
    if isinstance(cfg, (NgramConfig, NeuralConfig, MixtureConfig)):
        return cfg
    if not isinstance(cfg, Mapping):
        raise ConfigError(f"{where}: expected a model configuration (a mapping with 'kind'), got {cfg!r}")
    kind = cfg.get("kind")
    if kind not in MODEL_CONFIGS:
        raise ConfigError(f"{where}.kind must be one of {sorted(MODEL_CONFIGS)}, got {kind!r}")
    return build(MODEL_CONFIGS[str(kind)], cfg, where=where)


__all__ = ["NgramConfig", "MixtureConfig", "LSTMConfig", "TransformerConfig", "MODEL_CONFIGS", "model_config"]
