"""Shape poses: the catalogue that subdivides each support pose by whole-body configuration.

Each support-pose interval is described by the 12-D vector of the four end-effectors (LF, RF, LH,
RH xyz, metres) relative to the pelvis in the body frame at the interval's middle frame
(:meth:`Motion.end_effectors_body_m`; paper, Section II-C).

``method="code"`` (the paper): each extremity is *front* (``F``), *near* (``N``) or *behind*
(``B``) along the body's forward axis: x > +near_m is F, x < -near_m is B (``foot_near_m`` for the
feet, ``hand_near_m`` for the hands). The code of a sample is the four letters in the order LF, RF,
LH, RH (``"FBNN"``). Within a support pose, every code seen at least ``min_count`` times is a
shape pose, represented by the medoid of its samples (the sample with the least summed Euclidean
distance to the others; ties: the earliest sample). Codes seen less often get no shape pose of
their own (their samples are classified like new data); if no code of a support pose reaches
``min_count``, the most frequent one is kept so every support pose seen in fit has a token.

``method="cluster"`` (data-driven, the paper's future work): per support pose, k-medoids in the
12-D space with a seeded generator, k = the smallest k in 1..max_clusters whose mean distance to
the medoid is at most ``cluster_radius_m`` (and no cluster smaller than ``min_count`` where
possible).

Token names are ``<support>_<k>``, k = 1, 2, ... numbering the shape poses of a support pose by
descending number of training samples, ties broken by the code (method code) or by the medoid's
vector (lexicographically, method cluster). Classification picks the nearest representative of
the interval's support pose (Euclidean, 12-D). A support pose never seen in fit raises
:class:`UnknownTokenError` (``unseen_support="error"``) or, with ``unseen_support="unk"``, gives
the token ``<support>_0`` (documented as "shape unknown").
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from motionlm._io import atomic_write_json
from motionlm.errors import ConfigError, CorpusFormatError, InvalidRecordError, NotFittedError, ShapeError, UnknownTokenError
from motionlm.motion.record import LIMBS, Motion
from motionlm.segmentation.support import SupportInterval
from motionlm.segmentation.taxonomy import support_limbs, token_support

CATALOGUE_FORMAT = "motionlm.shape_pose_catalogue"
CATALOGUE_VERSION = 1


class CatalogueFormatError(CorpusFormatError):
    """A catalogue JSON file is malformed (names the file and the element)."""


@dataclass(frozen=True, eq=False, kw_only=True)
class ShapeSample:
    """One support-pose interval as a shape sample.

    support: the support-pose name.
    vec12: (12,) LF, RF, LH, RH xyz relative to the pelvis, body frame, metres.
    skeleton_names, skeleton_parents: the skeleton's joints (empty where the motion has none).
    skeleton_body_m: (J, 3) joint positions relative to the pelvis in the body frame, or None.
    source: where it comes from ('<motion source>#<interval index>').
    """

    support: str
    vec12: NDArray[np.float64]
    skeleton_body_m: NDArray[np.float64] | None = None
    skeleton_names: tuple[str, ...] = ()
    skeleton_parents: tuple[int, ...] = ()
    source: str = ""

    def __post_init__(self) -> None:
        support_limbs(self.support)
        vec = np.array(self.vec12, dtype=np.float64)
        if vec.shape != (12,):
            raise ShapeError(f"ShapeSample.vec12 ({self.source or self.support}): expected shape (12,), got {vec.shape}")
        if not np.all(np.isfinite(vec)):
            raise InvalidRecordError(f"ShapeSample.vec12 ({self.source or self.support}) holds NaN or inf")
        vec.flags.writeable = False
        object.__setattr__(self, "vec12", vec)
        if self.skeleton_body_m is not None:
            sk = np.array(self.skeleton_body_m, dtype=np.float64)
            if sk.ndim != 2 or sk.shape[1] != 3 or len(self.skeleton_parents) != sk.shape[0]:
                raise ShapeError(f"ShapeSample.skeleton_body_m: expected (J, 3) with J = len(skeleton_parents) = "
                                 f"{len(self.skeleton_parents)}, got {sk.shape}")
            sk.flags.writeable = False
            object.__setattr__(self, "skeleton_body_m", sk)
        object.__setattr__(self, "skeleton_names", tuple(self.skeleton_names))
        object.__setattr__(self, "skeleton_parents", tuple(int(p) for p in self.skeleton_parents))


def sample_from_interval(motion: Motion, interval: SupportInterval, *, source: str | None = None) -> ShapeSample:
    """The shape sample of ``interval``: the 12-D vector (and the skeleton, when the motion has one)
    at the interval's middle frame."""
    t = interval.mid_index
    if not 0 <= t < motion.n_frames:
        raise InvalidRecordError(f"interval {interval.support} [{interval.start_index}, {interval.end_index}) "
                                 f"lies outside the motion's {motion.n_frames} frames")
    vec = motion.end_effectors_body_m(int(t))
    sk_body = None
    names: tuple[str, ...] = ()
    parents: tuple[int, ...] = ()
    if motion.skeleton is not None:
        R = motion.R_world_body[t]
        rel = motion.skeleton.p_world_m[t] - motion.points_world_m["pelvis"][t]
        sk_body = rel @ R  # (J, 3): row-wise R^T d
        names, parents = motion.skeleton.names, motion.skeleton.parents
    if source is None:
        source = f"{motion.meta.get('source', '')}@{interval.start_s:.3f}s"
    return ShapeSample(support=interval.support, vec12=vec, skeleton_body_m=sk_body, skeleton_names=names,
                       skeleton_parents=parents, source=source)


def samples_from_motion(motion: Motion, intervals: Sequence[SupportInterval]) -> list[ShapeSample]:
    """One sample per interval, in order."""
    src = str(motion.meta.get("source", ""))
    return [sample_from_interval(motion, iv, source=f"{src}#{i}") for i, iv in enumerate(intervals)]


def shape_code(vec12: NDArray[np.float64], *, foot_near_m: float, hand_near_m: float) -> str:
    """The paper's front/near/behind code, one letter per extremity in the order LF, RF, LH, RH."""
    vec = np.asarray(vec12, dtype=np.float64).reshape(4, 3)
    out = []
    for i, limb in enumerate(LIMBS):
        near = foot_near_m if limb in ("LF", "RF") else hand_near_m
        x = vec[i, 0]
        out.append("F" if x > near else "B" if x < -near else "N")
    return "".join(out)


def _medoid_index(X: NDArray[np.float64]) -> int:
    """Index of the row with the least summed Euclidean distance to all rows (ties: first)."""
    return int(np.argmin(_pairwise_m(X).sum(axis=1)))


def _pairwise_m(X: NDArray[np.float64]) -> NDArray[np.float64]:
    """(n, n) Euclidean distances between the rows of X (n, 12)."""
    sq = np.einsum("ij,ij->i", X, X)
    return np.sqrt(np.maximum(sq[:, None] + sq[None, :] - 2.0 * (X @ X.T), 0.0))


def _kmedoids(D: NDArray[np.float64], k: int, rng: np.random.Generator, n_iter: int = 50) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Alternating k-medoids with k-means++ seeding on the distance matrix D (n, n).

    Returns (medoid row indices (k,), labels (n,))."""
    n = D.shape[0]
    medoids = [int(rng.integers(n))]
    for _ in range(1, k):
        d2 = np.min(D[:, medoids], axis=1) ** 2
        if d2.sum() <= 0:
            rest = [i for i in range(n) if i not in medoids]
            medoids.append(rest[0])
            continue
        medoids.append(int(rng.choice(n, p=d2 / d2.sum())))
    medoids_arr = np.array(medoids)
    for _ in range(n_iter):
        labels = np.argmin(D[:, medoids_arr], axis=1)
        new = medoids_arr.copy()
        for c in range(k):
            members = np.flatnonzero(labels == c)
            if members.size:
                new[c] = members[np.argmin(D[np.ix_(members, members)].sum(axis=1))]
        if np.array_equal(new, medoids_arr):
            break
        medoids_arr = new
    labels = np.argmin(D[:, medoids_arr], axis=1)
    return medoids_arr, labels


@dataclass(frozen=True, kw_only=True)
class CatalogueParams:
    """The catalogue's parameters (conf/segmentation/default.yaml, key ``catalogue``; the defaults
    of :class:`ShapePoseCatalogue`, which documents them). The paper publishes no thresholds."""

    method: str = "code"
    foot_near_m: float = 0.12
    hand_near_m: float = 0.15
    min_count: int = 3
    max_clusters: int = 12
    cluster_radius_m: float = 0.12
    random_state: int | None = 0
    unseen_support: str = "error"

    def __post_init__(self) -> None:
        if self.random_state is not None and (isinstance(self.random_state, bool) or self.random_state < 0):
            raise ConfigError(f"random_state must be null or an integer seed >= 0, got {self.random_state!r}")
        ShapePoseCatalogue(**self.as_kwargs())._validate_params()

    def as_kwargs(self) -> dict:
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}


_DEFAULT_PARAMS = {f.name: f.default for f in dataclasses.fields(CatalogueParams)}


class ShapePoseCatalogue:
    """The shape-pose catalogue (scikit-learn style: ``__init__`` stores, ``fit`` learns).

    method: 'code' (the paper's front/near/behind code, medoid per code) or 'cluster'
        (k-medoids per support pose with a data-driven k).
    foot_near_m, hand_near_m: half width of the 'near' band along the forward axis (method code).
    min_count: minimum samples for a code (or cluster) to become a shape pose.
    max_clusters, cluster_radius_m: method cluster's k search (see the module docstring).
    random_state: seed (int) or np.random.Generator for method cluster.
    unseen_support: 'error' or 'unk' (what classify does with a support pose unseen in fit).

    Learned attributes: ``representatives_`` (token -> (12,) vector), ``tokens_`` (all tokens,
    sorted by support pose then k), ``support_tokens_`` (support -> its tokens), ``codes_`` (token
    -> code or None), ``counts_`` (token -> training samples assigned by fit), ``skeletons_``
    (token -> (names, parents, (J, 3) body-frame joints) or None), ``n_samples_``.
    """

    def __init__(self, method: str = _DEFAULT_PARAMS["method"], *, foot_near_m: float = _DEFAULT_PARAMS["foot_near_m"],
                 hand_near_m: float = _DEFAULT_PARAMS["hand_near_m"], min_count: int = _DEFAULT_PARAMS["min_count"],
                 max_clusters: int = _DEFAULT_PARAMS["max_clusters"],
                 cluster_radius_m: float = _DEFAULT_PARAMS["cluster_radius_m"],
                 random_state: int | np.random.Generator | None = _DEFAULT_PARAMS["random_state"],
                 unseen_support: str = _DEFAULT_PARAMS["unseen_support"]) -> None:
        self.method = method
        self.foot_near_m = foot_near_m
        self.hand_near_m = hand_near_m
        self.min_count = min_count
        self.max_clusters = max_clusters
        self.cluster_radius_m = cluster_radius_m
        self.random_state = random_state
        self.unseen_support = unseen_support

    # ---------------------------------------------------------------- parameters

    _PARAMS = ("method", "foot_near_m", "hand_near_m", "min_count", "max_clusters", "cluster_radius_m",
               "random_state", "unseen_support")

    def get_params(self) -> dict:
        return {name: getattr(self, name) for name in self._PARAMS}

    def _validate_params(self) -> None:
        if self.method not in ("code", "cluster"):
            raise ConfigError(f"ShapePoseCatalogue: method must be 'code' or 'cluster', got {self.method!r}")
        if self.unseen_support not in ("error", "unk"):
            raise ConfigError(f"ShapePoseCatalogue: unseen_support must be 'error' or 'unk', got {self.unseen_support!r}")
        if not (isinstance(self.min_count, int) and self.min_count >= 1):
            raise ConfigError(f"ShapePoseCatalogue: min_count must be an int >= 1, got {self.min_count!r}")
        if not (isinstance(self.max_clusters, int) and self.max_clusters >= 1):
            raise ConfigError(f"ShapePoseCatalogue: max_clusters must be an int >= 1, got {self.max_clusters!r}")
        for name in ("foot_near_m", "hand_near_m", "cluster_radius_m"):
            if not getattr(self, name) >= 0:
                raise ConfigError(f"ShapePoseCatalogue: {name} must be >= 0, got {getattr(self, name)!r}")

    def _rng(self) -> np.random.Generator:
        if isinstance(self.random_state, np.random.Generator):
            return self.random_state
        return np.random.default_rng(self.random_state)

    # ---------------------------------------------------------------- fit

    def fit(self, samples: Iterable[ShapeSample]) -> "ShapePoseCatalogue":
        """Learn the shape poses of every support pose in ``samples``; returns self."""
        self._validate_params()
        samples = list(samples)
        if not samples:
            raise InvalidRecordError("ShapePoseCatalogue.fit: no samples; segment at least one motion first")
        for i, s in enumerate(samples):
            if not isinstance(s, ShapeSample):
                raise InvalidRecordError(f"ShapePoseCatalogue.fit: samples[{i}] is a {type(s).__name__}, expected ShapeSample "
                                         "(build them with sample_from_interval)")
        by_support: dict[str, list[ShapeSample]] = {}
        for s in samples:
            by_support.setdefault(s.support, []).append(s)
        rng = self._rng()
        reps: dict[str, NDArray[np.float64]] = {}
        codes: dict[str, str | None] = {}
        counts: dict[str, int] = {}
        skeletons: dict[str, tuple | None] = {}
        support_tokens: dict[str, tuple[str, ...]] = {}
        for support in sorted(by_support):
            group = by_support[support]
            X = np.stack([s.vec12 for s in group])
            if self.method == "code":
                found = self._fit_codes(X)
            else:
                found = self._fit_clusters(X, rng)
            tokens = []
            for k, (medoid, count, code) in enumerate(found, start=1):
                token = f"{support}_{k}"
                tokens.append(token)
                reps[token] = X[medoid].copy()
                reps[token].flags.writeable = False
                codes[token] = code
                counts[token] = count
                sk = group[medoid]
                skeletons[token] = (None if sk.skeleton_body_m is None
                                    else (sk.skeleton_names, sk.skeleton_parents, sk.skeleton_body_m))
            support_tokens[support] = tuple(tokens)
        self._set_learned(reps, codes, skeletons, support_tokens)
        self.n_samples_ = len(samples)
        # counts_: how many training samples classify() assigns to each token
        assigned = Counter(self.classify(s.support, s.vec12) for s in samples)
        self.counts_ = {t: int(assigned.get(t, 0)) for t in self.tokens_}
        return self

    def _set_learned(self, reps: dict, codes: dict, skeletons: dict, support_tokens: Mapping[str, Sequence[str]]) -> None:
        """Store what fit or from_dict learned; ``support_tokens_`` and ``tokens_`` are sorted by support pose."""
        self.representatives_ = reps
        self.codes_ = codes
        self.skeletons_ = skeletons
        self.support_tokens_ = {sup: tuple(toks) for sup, toks in sorted(support_tokens.items())}
        self.tokens_ = tuple(t for toks in self.support_tokens_.values() for t in toks)

    def _fit_codes(self, X: NDArray[np.float64]) -> list[tuple[int, int, str | None]]:
        """[(medoid row, count, code)] in token order."""
        code_of = [shape_code(x, foot_near_m=self.foot_near_m, hand_near_m=self.hand_near_m) for x in X]
        freq = Counter(code_of)
        ordered = sorted(freq, key=lambda c: (-freq[c], c))
        kept = [c for c in ordered if freq[c] >= self.min_count] or ordered[:1]
        out = []
        for code in kept:
            rows = np.flatnonzero(np.array(code_of) == code)
            out.append((int(rows[_medoid_index(X[rows])]), int(freq[code]), code))
        return out

    def _fit_clusters(self, X: NDArray[np.float64], rng: np.random.Generator) -> list[tuple[int, int, str | None]]:
        n = X.shape[0]
        k_max = max(1, min(self.max_clusters, n // self.min_count))
        D = _pairwise_m(X)
        chosen = None
        for k in range(1, k_max + 1):
            medoids, labels = _kmedoids(D, k, rng)
            sizes = np.bincount(labels, minlength=k)
            if k > 1 and sizes.min() < self.min_count:
                break  # more clusters would split off clusters too small to keep
            chosen = (medoids, labels)
            spread = D[np.arange(n), medoids[labels]].mean()
            if spread <= self.cluster_radius_m:
                break
        medoids, labels = chosen
        sizes = np.bincount(labels, minlength=len(medoids))
        order = sorted(range(len(medoids)), key=lambda c: (-sizes[c], tuple(X[medoids[c]])))
        return [(int(medoids[c]), int(sizes[c]), None) for c in order]

    # ---------------------------------------------------------------- use

    def _check_fitted(self) -> None:
        if not hasattr(self, "representatives_"):
            raise NotFittedError("This ShapePoseCatalogue instance is not fitted yet. Call 'fit' with shape samples "
                                 "(or ShapePoseCatalogue.load a saved catalogue) before using it.")

    @property
    def supports_(self) -> tuple[str, ...]:
        self._check_fitted()
        return tuple(sorted(self.support_tokens_))

    def classify(self, support: str, vec12: NDArray[np.float64]) -> str:
        """The token of the nearest representative of ``support`` (Euclidean in the 12-D space).

        vec12: (12,) LF, RF, LH, RH xyz relative to the pelvis in the body frame, metres.
        Raises UnknownTokenError for a support pose unseen in fit (unless unseen_support='unk').
        """
        self._check_fitted()
        vec = np.asarray(vec12, dtype=np.float64)
        if vec.shape != (12,):
            raise ShapeError(f"ShapePoseCatalogue.classify: vec12 must have shape (12,), got {vec.shape}")
        tokens = self.support_tokens_.get(support)
        if tokens is None:
            support_limbs(support)  # a malformed name raises its own error
            if self.unseen_support == "unk":
                return f"{support}_0"
            raise UnknownTokenError(
                f"support pose {support!r} was not seen when the catalogue was fitted (it knows {list(self.supports_)}); "
                "fit on data that contains it, or use unseen_support='unk' to map it to "
                f"'{support}_0'")
        R = np.stack([self.representatives_[t] for t in tokens])
        return tokens[int(np.argmin(np.linalg.norm(R - vec, axis=1)))]

    def classify_samples(self, samples: Iterable[ShapeSample]) -> list[str]:
        """classify() for each sample."""
        return [self.classify(s.support, s.vec12) for s in samples]

    def shape_counts(self) -> dict[str, int]:
        """Support pose -> number of shape poses (tokens)."""
        self._check_fitted()
        return {sup: len(toks) for sup, toks in sorted(self.support_tokens_.items())}

    # ---------------------------------------------------------------- persistence

    def to_dict(self) -> dict:
        self._check_fitted()
        params = self.get_params()
        if isinstance(params["random_state"], np.random.Generator):
            params["random_state"] = None
        tokens = {}
        for t in self.tokens_:
            entry = {"vec12": [float(v) for v in self.representatives_[t]], "code": self.codes_[t],
                     "count": self.counts_[t]}
            sk = self.skeletons_.get(t)
            if sk is not None:
                names, parents, p = sk
                entry["skeleton"] = {"names": list(names), "parents": list(parents),
                                     "p_body_m": [[float(v) for v in row] for row in p]}
            tokens[t] = entry
        return {"format": CATALOGUE_FORMAT, "version": CATALOGUE_VERSION, "params": params,
                "n_samples": self.n_samples_, "tokens": tokens}

    def save(self, path: str | os.PathLike) -> Path:
        """Write the fitted catalogue as one versioned JSON file (atomically)."""
        return atomic_write_json(path, self.to_dict())

    @classmethod
    def load(cls, path: str | os.PathLike) -> "ShapePoseCatalogue":
        """Read a catalogue written by :meth:`save`. Raises CatalogueFormatError naming the file/element."""
        path = Path(path)
        try:
            d = json.loads(path.read_text(encoding="utf-8"))
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise CatalogueFormatError(f"{path}: not a JSON file ({exc}); expected a catalogue written by "
                                       "ShapePoseCatalogue.save") from exc
        return cls.from_dict(d, where=str(path))

    @classmethod
    def from_dict(cls, d: Mapping, *, where: str = "<dict>") -> "ShapePoseCatalogue":
        if not isinstance(d, Mapping) or d.get("format") != CATALOGUE_FORMAT:
            raise CatalogueFormatError(f"{where}: 'format' must be {CATALOGUE_FORMAT!r}; is this a shape-pose catalogue?")
        if d.get("version") != CATALOGUE_VERSION:
            raise CatalogueFormatError(f"{where}: catalogue version {d.get('version')!r} is not supported "
                                       f"(this motionlm reads version {CATALOGUE_VERSION}); refit and save it again")
        params = d.get("params")
        if not isinstance(params, Mapping) or set(params) - set(cls._PARAMS):
            raise CatalogueFormatError(f"{where}: 'params' must be a mapping with keys among {cls._PARAMS}")
        tokens = d.get("tokens")
        if not isinstance(tokens, Mapping) or not tokens:
            raise CatalogueFormatError(f"{where}: 'tokens' must be a non-empty mapping token -> entry")
        cat = cls(**params)
        reps, codes, counts, skeletons, support_tokens = {}, {}, {}, {}, {}
        for token, entry in tokens.items():
            elem = f"{where}: tokens[{token!r}]"
            try:
                support = token_support(token)
            except UnknownTokenError as exc:
                raise CatalogueFormatError(f"{elem}: {exc}") from exc
            if not isinstance(entry, Mapping) or "vec12" not in entry:
                raise CatalogueFormatError(f"{elem}: expected a mapping with 'vec12' (12 numbers)")
            vec = entry["vec12"]
            if (not isinstance(vec, list) or len(vec) != 12
                    or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in vec)):
                raise CatalogueFormatError(f"{elem}.vec12: expected 12 finite numbers, got {vec!r:.80}")
            arr = np.array(vec, dtype=np.float64)
            arr.flags.writeable = False
            reps[token] = arr
            codes[token] = entry.get("code")
            counts[token] = int(entry.get("count", 0))
            sk = entry.get("skeleton")
            if sk is None:
                skeletons[token] = None
            else:
                try:
                    p = np.array(sk["p_body_m"], dtype=np.float64)
                    names, parents = tuple(sk["names"]), tuple(int(x) for x in sk["parents"])
                except (KeyError, TypeError, ValueError) as exc:
                    raise CatalogueFormatError(f"{elem}.skeleton: expected names, parents and p_body_m (J x 3)") from exc
                if p.ndim != 2 or p.shape[1] != 3 or len(parents) != p.shape[0] or len(names) != p.shape[0]:
                    raise CatalogueFormatError(f"{elem}.skeleton: p_body_m must be J x 3 with J names and parents, got {p.shape}")
                p.flags.writeable = False
                skeletons[token] = (names, parents, p)
            support_tokens.setdefault(support, []).append(token)
        for support, toks in support_tokens.items():
            toks.sort(key=lambda t: int(t.rsplit("_", 1)[1]))
        cat._set_learned(reps, codes, skeletons, support_tokens)
        cat.counts_ = {t: counts[t] for t in cat.tokens_}
        cat.n_samples_ = int(d.get("n_samples", sum(counts.values())))
        return cat
