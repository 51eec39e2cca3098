"""PoseCorpus: one sentence of shape-pose tokens per motion, with CoM positions and metadata.

The corpus is what every model and the planner share:
- ``sentences``: one :class:`PoseSentence` per motion (tokens, the CoM at each token's interval
  middle, the interval times, and the source metadata);
- ``vocabulary()``: the tokens, sorted;
- ``transitions()``: every observed transition (origin, destination) with the count, mean, spread
  of the CoM translation (the norm of the CoM displacement between the two poses, paper III-B);
- ``folds(k)``: deterministic k-fold splits by motion (SRILM reference rule: fold j holds the
  motions with index % k == j, optionally after a seeded shuffle);
- SRILM text export/import (one sentence per line) and a JSON form that keeps everything;
- ``stats()``: the paper's Table I.
"""

from __future__ import annotations

import json
import math
from collections import Counter, defaultdict
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Iterable, Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from motionlm._io import atomic_write_json, atomic_write_text
from motionlm.errors import CorpusFormatError, InvalidRecordError
from motionlm.segmentation.taxonomy import SUPPORT_POSES, TABLE1_GROUPS, token_support

if TYPE_CHECKING:  # pragma: no cover  (pandas is imported where a table is built: not by the plan app)
    import pandas as pd

CORPUS_FORMAT_VERSION = 1
#: the columns of :meth:`PoseCorpus.transitions` (and keys of :meth:`PoseCorpus.transition_rows`)
TRANSITION_COLUMNS = ("origin", "destination", "count", "mean_m", "std_m", "min_m", "max_m")


@dataclass(frozen=True, eq=False, kw_only=True)
class PoseSentence:
    """One motion as a sentence of shape-pose tokens.

    tokens: (n,) token strings such as 'LFRF_1'.
    com_world_m: (n, 3) CoM at the middle of each token's support interval (NaN where unknown,
        e.g. a sentence read from SRILM text).
    start_s, end_s: (n,) interval bounds of each token (NaN where unknown).
    meta: source file, task, direction, subject_height_m, ...
    """

    tokens: tuple[str, ...]
    com_world_m: NDArray[np.float64]
    start_s: NDArray[np.float64]
    end_s: NDArray[np.float64]
    meta: Mapping[str, object] = field(default_factory=dict)

    def __post_init__(self) -> None:
        toks = tuple(str(t) for t in self.tokens)
        n = len(toks)
        com = np.array(self.com_world_m, dtype=np.float64).reshape(n, 3)
        start = np.array(self.start_s, dtype=np.float64).reshape(n)
        end = np.array(self.end_s, dtype=np.float64).reshape(n)
        for arr in (com, start, end):
            arr.flags.writeable = False
        object.__setattr__(self, "tokens", toks)
        object.__setattr__(self, "com_world_m", com)
        object.__setattr__(self, "start_s", start)
        object.__setattr__(self, "end_s", end)
        object.__setattr__(self, "meta", dict(self.meta))
        for t in toks:  # SRILM's separators only: another Unicode space (NBSP) is part of a word
            if not t or any(c in " \t\r\n" for c in t):
                raise InvalidRecordError(f"PoseSentence: token {t!r} is empty or holds a space, tab, CR or newline "
                                         "(SRILM's word separators)")

    @classmethod
    def from_tokens(cls, tokens: Sequence[str], meta: Mapping[str, object] | None = None) -> "PoseSentence":
        n = len(tokens)
        nan = np.full(n, np.nan)
        return cls(tokens=tuple(tokens), com_world_m=np.full((n, 3), np.nan), start_s=nan, end_s=nan, meta=meta or {})

    def __len__(self) -> int:
        return len(self.tokens)

    def translations_m(self) -> NDArray[np.float64]:
        """(n-1,) CoM translation of each transition (norm of the CoM displacement)."""
        return np.linalg.norm(np.diff(self.com_world_m, axis=0), axis=1)

    def to_dict(self) -> dict:
        return {
            "tokens": list(self.tokens),
            "com_world_m": _nan_to_none(self.com_world_m.tolist()),
            "start_s": _nan_to_none(self.start_s.tolist()),
            "end_s": _nan_to_none(self.end_s.tolist()),
            "meta": dict(self.meta),
        }

    @classmethod
    def from_dict(cls, d: Mapping) -> "PoseSentence":
        return cls(
            tokens=tuple(d["tokens"]),
            com_world_m=np.array(_none_to_nan(d["com_world_m"]), dtype=np.float64).reshape(-1, 3),
            start_s=np.array(_none_to_nan(d["start_s"]), dtype=np.float64),
            end_s=np.array(_none_to_nan(d["end_s"]), dtype=np.float64),
            meta=d.get("meta", {}),
        )


def _nan_to_none(x):
    if isinstance(x, list):
        return [_nan_to_none(v) for v in x]
    return None if isinstance(x, float) and math.isnan(x) else x


def _none_to_nan(x):
    if isinstance(x, list):
        return [_none_to_nan(v) for v in x]
    return float("nan") if x is None else x


@dataclass(frozen=True, slots=True)
class Fold:
    """One cross-validation fold: indices of training and test motions."""

    index: int
    train: tuple[int, ...]
    test: tuple[int, ...]


class PoseCorpus:
    """An immutable list of PoseSentences with the derived statistics every stage needs."""

    def __init__(self, sentences: Iterable[PoseSentence], *, meta: Mapping[str, object] | None = None) -> None:
        self.sentences: tuple[PoseSentence, ...] = tuple(sentences)
        self.meta: dict = dict(meta or {})

    # ---- basic access ---------------------------------------------------------------------
    def __len__(self) -> int:
        return len(self.sentences)

    def __getitem__(self, i: int) -> PoseSentence:
        return self.sentences[i]

    def __iter__(self):
        return iter(self.sentences)

    def token_lists(self) -> list[list[str]]:
        return [list(s.tokens) for s in self.sentences]

    @property
    def n_tokens(self) -> int:
        return sum(len(s) for s in self.sentences)

    def vocabulary(self) -> list[str]:
        """The distinct tokens, sorted."""
        return sorted({t for s in self.sentences for t in s.tokens})

    def subset(self, indices: Iterable[int]) -> "PoseCorpus":
        return PoseCorpus([self.sentences[i] for i in indices], meta=self.meta)

    # ---- folds ----------------------------------------------------------------------------
    def folds(self, n_folds: int = 5, *, seed: int | None = None) -> list[Fold]:
        """Deterministic k-fold splits by motion, keeping each ``meta["group"]`` in one fold.

        Motions that share a ``group`` (the synthetic generator's opt-in mirrored pairs, which
        replay one set of draws) always land in the same fold, so a fold's test motions never
        have a twin in its training motions. Groups are ranked by first appearance; without a
        seed, fold j holds the groups whose rank r has r % n_folds == j (with every motion its own
        group, as in a corpus without groups, this is the rule of shared/reference/srilm/cv:
        motion i in fold i % n_folds). With a seed, the groups are first permuted by
        ``np.random.default_rng(seed)``.
        """
        n = len(self.sentences)
        keys = [s.meta.get("group", f"#motion{i}") for i, s in enumerate(self.sentences)]
        groups = list(dict.fromkeys(str(k) for k in keys))
        if not 2 <= n_folds <= max(len(groups), 2):
            raise InvalidRecordError(f"folds: need 2 <= n_folds <= {len(groups)} (motions, or groups of motions that "
                                     f"must share a fold), got {n_folds}")
        order = np.arange(len(groups)) if seed is None else np.random.default_rng(seed).permutation(len(groups))
        fold_of_group = {groups[int(g)]: k % n_folds for k, g in enumerate(order)}
        fold_of = [fold_of_group[str(k)] for k in keys]
        out = []
        for j in range(n_folds):
            test = tuple(i for i in range(n) if fold_of[i] == j)
            train = tuple(i for i in range(n) if fold_of[i] != j)
            out.append(Fold(j, train, test))
        return out

    # ---- transitions and translations -----------------------------------------------------
    def transition_rows(self) -> list[dict]:
        """The rows of :meth:`transitions` as plain dicts (keys :data:`TRANSITION_COLUMNS`), without
        pandas: what the planner's translation model reads (the plan app does not import pandas)."""
        acc: dict[tuple[str, str], list[float]] = defaultdict(list)
        for s in self.sentences:
            tr = s.translations_m()
            for k in range(len(s) - 1):
                acc[(s.tokens[k], s.tokens[k + 1])].append(float(tr[k]))
        rows = []
        for (a, b), vals in sorted(acc.items()):
            v = np.asarray(vals)
            finite = v[np.isfinite(v)]
            rows.append({
                "origin": a, "destination": b, "count": len(v),
                "mean_m": float(finite.mean()) if finite.size else float("nan"),
                "std_m": float(finite.std()) if finite.size else float("nan"),
                "min_m": float(finite.min()) if finite.size else float("nan"),
                "max_m": float(finite.max()) if finite.size else float("nan"),
            })
        return rows

    def transitions(self) -> pd.DataFrame:
        """Every observed transition: origin, destination, count, mean/std/min/max translation (m).

        Sorted by (origin, destination). Translations are NaN where CoM positions are unknown.
        """
        import pandas as pd

        return pd.DataFrame(self.transition_rows(), columns=list(TRANSITION_COLUMNS))

    # ---- Table I --------------------------------------------------------------------------
    def stats(self) -> pd.DataFrame:
        """The paper's Table I: per support pose, occurrences and number of distinct shape poses,
        plus a 'Total' row; ``df.attrs`` holds transitions and transitions used >= 10 times."""
        import pandas as pd

        occ: Counter = Counter()
        shapes: dict[str, set] = defaultdict(set)
        for s in self.sentences:
            for t in s.tokens:
                sup = token_support(t)
                occ[sup] += 1
                shapes[sup].add(t)
        rows = []
        for group, sups in TABLE1_GROUPS:
            for sup in sups:
                rows.append({"group": group, "support_pose": sup, "occurrences": occ.get(sup, 0),
                             "shape_poses": len(shapes.get(sup, ()))})
        other = sorted(set(occ) - set(SUPPORT_POSES))
        for sup in other:
            rows.append({"group": "other", "support_pose": sup, "occurrences": occ[sup], "shape_poses": len(shapes[sup])})
        df = pd.DataFrame(rows)
        total = {"group": "Total", "support_pose": "", "occurrences": int(df["occurrences"].sum()),
                 "shape_poses": int(df["shape_poses"].sum())}
        df = pd.concat([df, pd.DataFrame([total])], ignore_index=True)
        tr = self.transitions()
        df.attrs["transitions"] = int(len(tr))
        df.attrs["transitions_ge10"] = int((tr["count"] >= 10).sum()) if len(tr) else 0
        df.attrs["motions"] = len(self.sentences)
        return df

    # ---- I/O ------------------------------------------------------------------------------
    def to_srilm_text(self, path: str | Path | None = None) -> str:
        """One sentence per line, tokens separated by single spaces (SRILM ``-text``)."""
        text = "".join(" ".join(s.tokens) + "\n" for s in self.sentences)
        if path is not None:
            atomic_write_text(path, text)
        return text

    @classmethod
    def from_srilm_text(cls, path: str | Path) -> "PoseCorpus":
        """Read SRILM text with SRILM's rules, as ``motionlm-ngram-count -text`` reads it (words split
        on spaces, tabs and CRs only, empty lines skipped, a leading BOM and explicit ``<s>``/``</s>``
        at the ends of a line dropped, a line of tags only an empty sentence, gzip read
        transparently). CoM positions are unknown (NaN)."""
        from motionlm._io import open_input, srilm_sentences

        path = Path(path)
        try:
            raw = open_input(path)
        except OSError as exc:
            raise CorpusFormatError(f"{path}: cannot read corpus: {exc.strerror or exc}") from exc
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise CorpusFormatError(f"{path}: not UTF-8 text (byte {exc.start}); expected one sentence per line") from exc
        if "\x00" in text:
            raise CorpusFormatError(f"{path}: holds NUL bytes; expected a text file with one sentence per line")
        sents = [PoseSentence.from_tokens(words, {"source": str(path), "line": i})
                 for i, words in srilm_sentences(text)]
        if not sents:
            raise CorpusFormatError(f"{path}: no sentences (the file is empty or holds only blank lines)")
        return cls(sents, meta={"source": str(path)})

    def to_json(self, path: str | Path | None = None) -> dict:
        obj = {"format": "motionlm.PoseCorpus", "version": CORPUS_FORMAT_VERSION, "meta": self.meta,
               "sentences": [s.to_dict() for s in self.sentences]}
        if path is not None:
            atomic_write_json(path, obj)
        return obj

    @classmethod
    def from_json(cls, path_or_obj: str | Path | Mapping) -> "PoseCorpus":
        if isinstance(path_or_obj, Mapping):
            obj, where = path_or_obj, "<dict>"
        else:
            where = str(path_or_obj)
            try:
                obj = json.loads(Path(path_or_obj).read_text(encoding="utf-8"))
            except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
                raise CorpusFormatError(f"{where}: cannot read PoseCorpus JSON: {exc}") from exc
        if not isinstance(obj, Mapping):
            raise CorpusFormatError(f"{where}: not a motionlm.PoseCorpus JSON file (a JSON {type(obj).__name__}, "
                                    "expected an object with format, version and sentences)")
        if obj.get("format") != "motionlm.PoseCorpus":
            raise CorpusFormatError(f"{where}: not a motionlm.PoseCorpus JSON file (format={obj.get('format')!r})")
        if obj.get("version") != CORPUS_FORMAT_VERSION:
            raise CorpusFormatError(f"{where}: PoseCorpus version {obj.get('version')} is not supported "
                                    f"(this motionlm reads version {CORPUS_FORMAT_VERSION})")
        try:
            sents = [PoseSentence.from_dict(d) for d in obj["sentences"]]
        except (KeyError, TypeError, ValueError) as exc:
            raise CorpusFormatError(f"{where}: malformed sentence record: {exc}") from exc
        return cls(sents, meta=obj.get("meta", {}))
