"""Where a study's corpus comes from: a small spec turned into a PoseCorpus.

source:
- ``default``: ``motionlm.prepare.default_corpus(seed)``, the default 140-motion synthetic corpus;
- ``srilm_text``: an SRILM text file (one sentence per line), e.g. the SRILM reference corpus;
- ``json``: a PoseCorpus JSON file written by ``experiments/prepare.py``;
- ``synthetic``: ``n_motions`` generated motions (see :func:`synthetic_corpus`);
- ``prepare``: a run directory of ``experiments/prepare.py`` (its corpus.json and catalogue.json).

:class:`CorpusSpec` and :class:`CVConfig` are the ``corpus`` and ``cv`` of every app (Hydra
structured configs, ``motionlm.pipeline.schema``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

from motionlm.corpus import PoseCorpus
from motionlm.errors import ConfigError

SOURCES = ("default", "srilm_text", "json", "synthetic", "prepare")
DEFAULT_CORPUS_MOTIONS = 140


@dataclass(frozen=True, kw_only=True)
class CorpusSpec:
    """Where the corpus comes from (see the module docstring): ``source``, the file or folder
    ``path`` (srilm_text, json, prepare), the generator ``seed`` (default, synthetic) and
    ``n_motions`` (synthetic)."""

    source: str = "default"
    path: str | None = None
    seed: int = 0
    n_motions: int | None = None

    def __post_init__(self) -> None:
        if self.source not in SOURCES:
            raise ConfigError(f"corpus.source must be one of {SOURCES}, got {self.source!r}")
        if self.source in ("srilm_text", "json", "prepare") and not self.path:
            raise ConfigError(f"corpus.source={self.source} needs corpus.path (the "
                              f"{'run directory' if self.source == 'prepare' else 'file'} to read)")
        if self.source == "synthetic" and (self.n_motions is None or self.n_motions < 2):
            raise ConfigError(f"corpus.source=synthetic needs corpus.n_motions >= 2, got {self.n_motions}")
        if self.seed < 0:
            raise ConfigError(f"corpus.seed must be >= 0, got {self.seed}")
        # a setting the source does not read would be silently ignored: refuse it
        if self.path is not None and self.source in ("default", "synthetic"):
            raise ConfigError(f"corpus.path={self.path}: corpus.source={self.source} generates its corpus and reads "
                              "no file; give corpus.source=srilm_text, json or prepare to read one")
        if self.n_motions is not None and self.source != "synthetic":
            what = f"is the {DEFAULT_CORPUS_MOTIONS}-motion corpus" if self.source == "default" else "reads its motions"
            raise ConfigError(f"corpus.n_motions={self.n_motions}: only corpus.source=synthetic takes a number of "
                              f"motions (corpus.source={self.source} {what})")
        if self.seed != 0 and self.source not in ("default", "synthetic"):
            raise ConfigError(f"corpus.seed={self.seed}: corpus.source={self.source} reads its corpus from "
                              "corpus.path, it has no generator seed (the model's seed is the top-level seed)")

    @classmethod
    def from_mapping(cls, cfg: Mapping) -> "CorpusSpec":
        from motionlm._config import build

        return build(cls, cfg, where="corpus")

    def to_dict(self) -> dict:
        return {"source": self.source, "path": self.path, "seed": self.seed, "n_motions": self.n_motions}


@dataclass(frozen=True, kw_only=True)
class CVConfig:
    """k-fold cross-validation by motion: ``n_folds`` (the paper: 5); ``fold_seed`` null = the
    SRILM reference rule (motion i in fold i % k), an integer shuffles the motions first."""

    n_folds: int = 5
    fold_seed: int | None = None

    def __post_init__(self) -> None:
        if self.n_folds < 2:
            raise ConfigError(f"cv.n_folds must be >= 2, got {self.n_folds}")
        if self.fold_seed is not None and self.fold_seed < 0:
            raise ConfigError(f"cv.fold_seed must be null or >= 0, got {self.fold_seed}")


def load_corpus(spec: CorpusSpec | Mapping) -> PoseCorpus:
    """The corpus a spec names (see the module docstring)."""
    if not isinstance(spec, CorpusSpec):
        spec = CorpusSpec.from_mapping(spec)
    if spec.source == "srilm_text":
        return PoseCorpus.from_srilm_text(Path(spec.path))
    if spec.source == "json":
        return PoseCorpus.from_json(Path(spec.path))
    if spec.source == "prepare":
        return load_corpus_and_catalogue(spec)[0]
    if spec.source == "default":
        return _default_corpus(spec.seed)
    return synthetic_corpus(int(spec.n_motions), seed=spec.seed)


def load_corpus_and_catalogue(spec: CorpusSpec | Mapping):
    """(corpus, its shape-pose catalogue or None): the generator's catalogue for ``default`` and
    ``synthetic``; for ``prepare`` and ``json`` the catalogue.json beside corpus.json, when there
    is one (the planner draws poses with it and resolves a ``neutral`` start)."""
    if not isinstance(spec, CorpusSpec):
        spec = CorpusSpec.from_mapping(spec)
    if spec.source in ("default", "synthetic"):
        from motionlm.prepare import default_corpus

        n = None if spec.source == "default" else int(spec.n_motions)
        return default_corpus(seed=spec.seed, n_motions=n) if n is not None else default_corpus(seed=spec.seed)
    if spec.source in ("prepare", "json"):
        path = Path(spec.path)
        if spec.source == "prepare":
            if not path.is_dir():
                raise ConfigError(f"corpus.path={spec.path}: not a directory (corpus.source=prepare takes the run "
                                  "directory of experiments/prepare.py, with corpus.json)")
            path = path / "corpus.json"
        corpus = PoseCorpus.from_json(path)
        cat_path = path.parent / "catalogue.json"
        catalogue = None
        if cat_path.is_file():
            from motionlm.segmentation.shapes import ShapePoseCatalogue

            catalogue = ShapePoseCatalogue.load(cat_path)
        return corpus, catalogue
    return load_corpus(spec), None


#: version of a corpus cache file (:func:`cached_corpus_and_catalogue`); a new one rebuilds old caches
CORPUS_CACHE_VERSION = 1
# the packages whose code makes a generated corpus: any change to them invalidates its cache
_GENERATOR_CODE = ("motion", "segmentation", "prepare.py", "corpus.py", "paper.py")


def corpus_cache_key(spec: CorpusSpec) -> str:
    """The sha256 (hex) naming a generated corpus's cache file: the spec, the cache version, the
    package version and the bytes of the generator's code (motionlm/motion, segmentation,
    prepare.py, corpus.py, paper.py), so a change to any of them gives another key."""
    import hashlib
    import json

    import motionlm

    root = Path(motionlm.__file__).resolve().parent
    h = hashlib.sha256(json.dumps({"spec": spec.to_dict(), "cache_version": CORPUS_CACHE_VERSION,
                                   "motionlm": getattr(motionlm, "__version__", "")}, sort_keys=True).encode())
    for name in _GENERATOR_CODE:
        where = root / name
        for f in sorted(where.rglob("*.py")) if where.is_dir() else [where]:
            h.update(f.relative_to(root).as_posix().encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()


def cached_corpus_and_catalogue(spec: CorpusSpec | Mapping, cache_dir: str | Path | None):
    """:func:`load_corpus_and_catalogue`, with a generated corpus (``default``, ``synthetic``) kept
    on disk: ``cache_dir/corpus-<key>.json`` (:func:`corpus_cache_key`) holds the corpus and its
    catalogue as prepare writes them, written atomically after the first build and read instead of
    regenerating. A file that does not read back (truncated, edited, another key inside) is
    rebuilt with a warning, never used. Other sources and ``cache_dir=None`` read as usual."""
    if not isinstance(spec, CorpusSpec):
        spec = CorpusSpec.from_mapping(spec)
    if cache_dir is None or spec.source not in ("default", "synthetic"):
        return load_corpus_and_catalogue(spec)
    import json
    import warnings

    from motionlm._io import atomic_write_json
    from motionlm.errors import MotionLMError
    from motionlm.segmentation.shapes import ShapePoseCatalogue

    key = corpus_cache_key(spec)
    path = Path(cache_dir) / f"corpus-{key[:32]}.json"
    if path.is_file():
        try:
            obj = json.loads(path.read_text(encoding="utf-8"))
            if not isinstance(obj, dict) or obj.get("key") != key:
                raise ValueError(f"its key is {obj.get('key') if isinstance(obj, dict) else None!r}, expected {key!r}")
            return PoseCorpus.from_json(obj["corpus"]), ShapePoseCatalogue.from_dict(obj["catalogue"], where=str(path))
        except (OSError, ValueError, KeyError, TypeError, AttributeError, MotionLMError) as exc:
            warnings.warn(f"{path}: unreadable corpus cache ({exc}); rebuilding it", RuntimeWarning, stacklevel=2)
    corpus, catalogue = load_corpus_and_catalogue(spec)
    atomic_write_json(path, {"key": key, "spec": spec.to_dict(), "corpus": corpus.to_json(),
                             "catalogue": catalogue.to_dict()}, indent=None)
    return corpus, catalogue


def _default_corpus(seed: int) -> PoseCorpus:
    from motionlm.prepare import default_corpus

    corpus, _catalogue = default_corpus(seed=seed)
    return corpus


def synthetic_corpus(n_motions: int, *, seed: int = 0) -> PoseCorpus:
    """A generated corpus of ``n_motions`` motions: ``motionlm.prepare.default_corpus(seed, n_motions=...)``."""
    from motionlm.prepare import default_corpus

    corpus, _catalogue = default_corpus(seed=seed, n_motions=n_motions)
    return corpus


__all__ = ["CorpusSpec", "CVConfig", "load_corpus", "load_corpus_and_catalogue", "cached_corpus_and_catalogue",
           "corpus_cache_key", "CORPUS_CACHE_VERSION", "synthetic_corpus", "SOURCES"]
