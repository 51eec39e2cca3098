"""Where a study's corpus comes from: a small spec turned into a PoseCorpus.

source:
- ``default``: ``motionlm.prepare.default_corpus(seed)``, the default 140-motion synthetic corpus;
- ``srilm_text``: an SRILM text file (one sentence per line), e.g. the SRILM reference corpus;
- ``json``: a PoseCorpus JSON file written by ``experiments/prepare.py``;
- ``synthetic``: ``n_motions`` generated motions (see :func:`synthetic_corpus`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

from motionlm.corpus import PoseCorpus
from motionlm.errors import ConfigError

SOURCES = ("default", "srilm_text", "json", "synthetic")
DEFAULT_CORPUS_MOTIONS = 140


@dataclass(frozen=True, kw_only=True)
class CorpusSpec:
    source: str = "default"
    path: str | None = None
    seed: int = 0
    n_motions: int | None = None

    def __post_init__(self) -> None:
        if self.source not in SOURCES:
            raise ConfigError(f"corpus.source must be one of {SOURCES}, got {self.source!r}")
        if self.source in ("srilm_text", "json") and not self.path:
            raise ConfigError(f"corpus.source={self.source} needs corpus.path (the file to read)")
        if self.source == "synthetic" and (self.n_motions is None or self.n_motions < 2):
            raise ConfigError(f"corpus.source=synthetic needs corpus.n_motions >= 2, got {self.n_motions}")

    @classmethod
    def from_mapping(cls, cfg: Mapping) -> "CorpusSpec":
        unknown = set(cfg) - {"source", "path", "seed", "n_motions"}
        if unknown:
            raise ConfigError(f"corpus: unknown key(s) {sorted(unknown)}; known: source, path, seed, n_motions")
        return cls(**dict(cfg))

    def to_dict(self) -> dict:
        return {"source": self.source, "path": self.path, "seed": self.seed, "n_motions": self.n_motions}


def load_corpus(spec: CorpusSpec | Mapping) -> PoseCorpus:
    """The corpus a spec names (see the module docstring)."""
    if not isinstance(spec, CorpusSpec):
        spec = CorpusSpec.from_mapping(spec)
    if spec.source == "srilm_text":
        return PoseCorpus.from_srilm_text(Path(spec.path))
    if spec.source == "json":
        return PoseCorpus.from_json(Path(spec.path))
    if spec.source == "default":
        return _default_corpus(spec.seed)
    return synthetic_corpus(int(spec.n_motions), seed=spec.seed)


def _default_corpus(seed: int) -> PoseCorpus:
    from motionlm.prepare import default_corpus

    corpus, _catalogue = default_corpus(seed=seed)
    return corpus


def synthetic_corpus(n_motions: int, *, seed: int = 0) -> PoseCorpus:
    """A generated corpus of ``n_motions`` motions: ``motionlm.prepare.default_corpus(seed, n_motions=...)``."""
    from motionlm.prepare import default_corpus

    corpus, _catalogue = default_corpus(seed=seed, n_motions=n_motions)
    return corpus


__all__ = ["CorpusSpec", "load_corpus", "synthetic_corpus", "SOURCES"]
