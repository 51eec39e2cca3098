"""The prepare stage: motions -> contacts -> support intervals -> shape-pose catalogue -> PoseCorpus.

The stages (the prepare job that writes them all into a run directory, ``experiments/prepare.py``,
is :func:`motionlm.pipeline.prepare.run_prepare`):

- :func:`load_motions` / :func:`open_motions`: the motions a ``data`` config names (the synthetic
  generator, files read with :func:`motionlm.motion.readers.read_motions`, or a folder:
  :func:`motionlm.motion.readers.scan_folder`), and the files a folder skipped;
- :func:`segment_and_sample` / :func:`segment_motions`: contacts, support intervals and shape
  samples per motion (:func:`motionlm.segmentation.segment_motion`, then the samples);
- :func:`build_corpus`: fit the catalogue on the shape samples and tokenise every motion into a
  :class:`~motionlm.corpus.PoseSentence` (tokens, CoM at each interval's middle frame, times, meta);
- :func:`default_corpus`: the default 140-motion synthetic corpus and its catalogue;
- :func:`table1`: the paper's Table I of a corpus beside the paper's own numbers;
- :func:`plausibility_rows`: the plausibility report's row of each motion
  (:mod:`motionlm.motion.plausibility`, with the share of flight found by the segmentation);
- the typed ``data`` and ``segmentation`` configs: :class:`SyntheticData`, :class:`RecordedData`,
  :class:`FolderData` (:func:`data_config`), :class:`SegmentationSettings`.

The catalogue of the default corpus is fitted on all its motions, as the paper built its shape
poses from its whole data set; the cross-validation stages refit nothing, they work on the tokens.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Iterable, Iterator, Mapping, Sequence

import numpy as np

from motionlm._config import build
from motionlm.corpus import PoseCorpus, PoseSentence
from motionlm.errors import ConfigError, InvalidRecordError, MotionFormatError
from motionlm.motion.normalize import NormaliseConfig, normalise_motion
from motionlm.motion.record import LIMBS, Motion
from motionlm.motion.synthetic import SyntheticConfig, generate_motions
from motionlm.segmentation.contacts import ContactConfig, ContactTracks
from motionlm.segmentation.shapes import CatalogueParams, ShapePoseCatalogue, ShapeSample, samples_from_motion
from motionlm.segmentation.support import SupportInterval, SupportSettings, segment_motion
from motionlm.segmentation.taxonomy import (FLIGHT, PAPER_TABLE1, PAPER_TOTALS, TABLE1_GROUPS, TOKEN_CLASSES, mirror_support,
                                            support_class, support_label)

if TYPE_CHECKING:  # pragma: no cover  (pandas is imported where a table is built: not by the plan app)
    import pandas as pd

#: The catalogue is fitted on the samples of at most this many motions (spread evenly over the
#: corpus); the medoid search is quadratic in a code's sample count. The default corpus (140)
#: is fitted on all its motions.
MAX_FIT_MOTIONS = 1400


@dataclass(frozen=True, kw_only=True)
class SegmentationSettings:
    """The ``segmentation`` config (conf/segmentation/default.yaml, whose schema this is): contact
    thresholds, the support-interval filter and the catalogue's parameters."""

    contacts: ContactConfig = field(default_factory=ContactConfig)
    support: SupportSettings = field(default_factory=SupportSettings)
    catalogue: CatalogueParams = field(default_factory=CatalogueParams)

    @classmethod
    def from_dict(cls, d: Mapping[str, Any] | None) -> "SegmentationSettings":
        """From a plain mapping with keys contacts, support, catalogue (each optional)."""
        return build(cls, d, where="segmentation")

    @property
    def min_duration_s(self) -> float:
        return self.support.min_duration_s

    @property
    def unsupported(self) -> str:
        return self.support.unsupported

    def new_catalogue(self) -> ShapePoseCatalogue:
        return ShapePoseCatalogue(**self.catalogue.as_kwargs())


@dataclass(frozen=True, kw_only=True)
class SyntheticData(SyntheticConfig):
    """conf/data/synthetic.yaml: the generator's parameters (:class:`SyntheticConfig`), plus
    ``source: synthetic`` and ``n_motions`` (null: trials_per_task x tasks; n: ceil(n / tasks)
    trials per task, the first n kept)."""

    source: str = "synthetic"
    n_motions: int | None = None

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.source != "synthetic":
            raise ConfigError(f"data.source: the generator's data config has source 'synthetic', got {self.source!r}")
        if self.n_motions is not None and self.n_motions < 1:
            raise ConfigError(f"data.n_motions: expected a positive integer or null, got {self.n_motions!r}")


@dataclass(frozen=True, kw_only=True)
class MotionFile:
    """One recording: its path and the reader options for this file alone."""

    path: str
    options: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True, kw_only=True)
class RecordedData:
    """conf/data/<recordings>.yaml (kit_mmm, opensim, deepmimic, ...): ``motions`` read with
    :func:`motionlm.motion.readers.read_motions` (a folder among them expands like
    ``data=folder``), ``options`` going to every file. strict: a motion outside the plausible
    ranges (:mod:`motionlm.motion.plausibility`) is an error, not a warning. normalise: the floor
    plane and treadmill options (:class:`motionlm.motion.normalize.NormaliseConfig`), applied to
    every motion read (:func:`motionlm.motion.normalize.normalise_motion`)."""

    source: str
    motions: tuple[MotionFile, ...] = ()
    options: dict[str, Any] = field(default_factory=dict)
    strict: bool = False
    normalise: NormaliseConfig = field(default_factory=NormaliseConfig)

    def __post_init__(self) -> None:
        if self.source in ("synthetic", "folder"):
            raise ConfigError(f"data.source={self.source} has its own data config (conf/data/{self.source}.yaml)")
        if not self.motions:
            raise ConfigError(f"data: source {self.source!r} needs a 'motions' list of files (see conf/data/kit_mmm.yaml)")


@dataclass(frozen=True, kw_only=True)
class FolderData:
    """conf/data/folder.yaml: every recording in the folder ``path`` (recursive, formats found by
    content; :func:`motionlm.motion.readers.scan_folder`). A relative path is taken from the
    working directory.

    options: reader options, each given to the readers that take it. options_by_pattern: ``{glob:
    {option: value}}`` for the files whose path relative to the folder matches (later patterns
    win; an option the file's reader does not take is an error). mmm_model: the MMM reference
    model for every MMM motion (default: the model file beside it). skip_unreadable: a motion file
    that fails to read is listed as skipped instead of stopping the run. strict: a motion outside
    the plausible ranges is an error, not a warning. normalise: as for :class:`RecordedData`.
    """

    source: str = "folder"
    path: str
    options: dict[str, Any] = field(default_factory=dict)
    options_by_pattern: dict[str, dict[str, Any]] = field(default_factory=dict)
    mmm_model: str | None = None
    skip_unreadable: bool = False
    strict: bool = False
    normalise: NormaliseConfig = field(default_factory=NormaliseConfig)

    def __post_init__(self) -> None:
        if self.source != "folder":
            raise ConfigError(f"data.source: the folder data config has source 'folder', got {self.source!r}")
        if not self.path:
            raise ConfigError("data.path: give the folder of recordings, e.g. data=folder data.path=recordings/")


def data_config(data: Mapping[str, Any] | SyntheticData | RecordedData | FolderData) -> SyntheticData | RecordedData | FolderData:
    """The typed ``data`` config: :class:`SyntheticData` for ``source: synthetic`` (the default),
    :class:`FolderData` for ``source: folder``, else :class:`RecordedData`. ``motions`` given as
    a string is refused (a list is expected); plain paths in the list become ``{path: ...}``."""
    if isinstance(data, (SyntheticData, RecordedData, FolderData)):
        return data
    if not isinstance(data, Mapping):
        raise ConfigError(f"data: expected a mapping (conf/data/*.yaml), got {data!r}")
    source = data.get("source", "synthetic")
    if source == "synthetic":
        return build(SyntheticData, data, where="data")
    if source == "folder":
        return build(FolderData, data, where="data")
    motions = data.get("motions")
    if isinstance(motions, (str, Path)):
        raise ConfigError(f"data.motions: expected a list of files or folders, got the string {str(motions)!r}; "
                          f"write data.motions=[{motions}] or use data=folder data.path={motions}")
    if isinstance(motions, (list, tuple)):
        data = {**data, "motions": [{"path": str(m)} if isinstance(m, (str, Path)) else m for m in motions]}
    return build(RecordedData, data, where="data")


# --------------------------------------------------------------------------------------------
# Stages
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False, kw_only=True)
class LoadedMotions:
    """The motions of a ``data`` config as they stream (:func:`open_motions`): ``motions`` yields
    each one; ``total`` is their number where known in advance; ``skipped`` lists the files of a
    folder that were not read (:class:`motionlm.motion.readers.SkippedFile`), and grows while
    ``motions`` runs when ``data.skip_unreadable`` records a file that failed to read."""

    motions: Iterator[Motion]
    total: int | None
    skipped: list[Any]


def open_motions(data: Mapping[str, Any], *, seed: int = 0) -> LoadedMotions:
    """The motions a ``data`` config names, streamed (see :func:`load_motions`), with the files
    skipped. A folder is scanned here (its errors come before any motion is read)."""
    data = dict(data)
    typed = data_config(data)
    if isinstance(typed, SyntheticData):
        cfg, n_motions = _synthetic_config(data)
        return LoadedMotions(motions=itertools.islice(generate_motions(cfg, seed=seed), n_motions),
                             total=n_motions or cfg.trials_per_task * len(cfg.tasks), skipped=[])
    from motionlm.motion.readers import SkippedFile, read_found, read_motions, scan_folder

    if isinstance(typed, RecordedData):
        return LoadedMotions(motions=(normalise_motion(m, typed.normalise)
                                      for m in read_motions(data["motions"], data.get("options") or {})),
                             total=None, skipped=[])
    scan = scan_folder(typed.path, options=typed.options, options_by_pattern=typed.options_by_pattern,
                       mmm_model=typed.mmm_model)
    skipped = list(scan.skipped)

    def read_all() -> Iterator[Motion]:
        for found in scan.motions:
            try:
                motion = read_found(found)
            except (MotionFormatError, InvalidRecordError) as exc:
                if not typed.skip_unreadable:
                    raise type(exc)(f"{exc} (data.skip_unreadable=true lists such a file as skipped and goes on)") from exc
                skipped.append(SkippedFile(relative_path=found.relative_path, reason=f"unreadable: {exc}"))
                continue
            yield normalise_motion(motion, typed.normalise)

    return LoadedMotions(motions=read_all(), total=len(scan.motions), skipped=skipped)


def load_motions(data: Mapping[str, Any], *, seed: int = 0) -> Iterator[Motion]:
    """The motions a ``data`` config names.

    ``source: synthetic`` (conf/data/synthetic.yaml): the generator, every other key a generator
    parameter; ``n_motions`` (optional) sets trials_per_task = ceil(n / tasks) and keeps the first
    n. ``source: folder`` (conf/data/folder.yaml): every motion file of the folder ``path``
    (:func:`motionlm.motion.readers.scan_folder`), in sorted order. Any other source
    (conf/data/kit_mmm.yaml, ...): the ``motions`` list (paths and per-file options) read with
    ``motionlm.motion.readers.read_motions(motions, options)``.
    """
    yield from open_motions(data, seed=seed).motions


def _synthetic_config(data: Mapping[str, Any]) -> tuple[SyntheticConfig, int | None]:
    """The generator config of a ``source: synthetic`` data mapping, and its ``n_motions`` (None: every trial)."""
    n_motions = data_config(data).n_motions
    cfg = SyntheticConfig.from_dict(data)
    if n_motions is not None:
        cfg = dataclasses.replace(cfg, trials_per_task=math.ceil(n_motions / len(cfg.tasks)))
    return cfg, n_motions


@dataclass(frozen=True, eq=False, kw_only=True)
class SegmentedMotion:
    """One motion after segmentation: its intervals, their shape samples, and what the corpus keeps."""

    meta: Mapping[str, Any]
    intervals: tuple[SupportInterval, ...]
    samples: tuple[ShapeSample, ...]
    com_mid_m: np.ndarray  # (n, 3) CoM at each interval's middle frame


def segment_and_sample(motion: Motion, settings: SegmentationSettings) -> tuple[ContactTracks, SegmentedMotion]:
    """Contacts, support intervals and shape samples of one motion: the segmentation stage's
    :func:`~motionlm.segmentation.segment_motion` under ``settings``, then a shape sample and the
    CoM at the middle frame of each interval."""
    tracks, intervals = segment_motion(motion, settings.contacts, min_duration_s=settings.min_duration_s,
                                       unsupported=settings.unsupported)
    samples = samples_from_motion(motion, intervals)
    mids = np.array([iv.mid_index for iv in intervals], dtype=np.int64)
    seg = SegmentedMotion(meta=dict(motion.meta), intervals=tuple(intervals), samples=tuple(samples),
                          com_mid_m=motion.com_world_m[mids])
    return tracks, seg


def segment_motions(motions: Iterable[Motion], settings: SegmentationSettings, *,
                    progress: bool = False, total: int | None = None) -> list[SegmentedMotion]:
    """:func:`segment_and_sample` for each motion, its SegmentedMotion (a tqdm bar with ``progress``)."""
    it: Iterable[Motion] = motions
    if progress:
        from tqdm.auto import tqdm

        it = tqdm(motions, total=total, desc="segment", unit="motion")
    return [segment_and_sample(m, settings)[1] for m in it]


def build_corpus(segmented: Sequence[SegmentedMotion], catalogue: ShapePoseCatalogue, *,
                 fit: bool = True, max_fit_motions: int = MAX_FIT_MOTIONS,
                 meta: Mapping[str, Any] | None = None) -> tuple[PoseCorpus, ShapePoseCatalogue]:
    """Tokenise segmented motions into a PoseCorpus (one sentence per motion).

    fit: fit ``catalogue`` first on the samples of (at most ``max_fit_motions``, evenly spread)
    motions; otherwise it must be fitted already. Each token is the catalogue's classification of
    its interval's 12-D shape vector; each sentence keeps the CoM at the interval middles, the
    interval times and the motion's metadata.
    """
    if not segmented:
        raise ConfigError("build_corpus: no motions to tokenise")
    if fit:
        n = len(segmented)
        pick = range(n) if n <= max_fit_motions else np.unique(np.linspace(0, n - 1, max_fit_motions).round().astype(int))
        catalogue.fit([s for i in pick for s in segmented[i].samples])
    sentences = []
    for seg in segmented:
        tokens = catalogue.classify_samples(seg.samples)
        sentences.append(PoseSentence(
            tokens=tuple(tokens), com_world_m=seg.com_mid_m,
            start_s=np.array([iv.start_s for iv in seg.intervals]), end_s=np.array([iv.end_s for iv in seg.intervals]),
            meta=seg.meta))
    return PoseCorpus(sentences, meta=dict(meta or {})), catalogue


def default_corpus(seed: int = 0, *, n_motions: int | None = None) -> tuple[PoseCorpus, ShapePoseCatalogue]:
    """The default synthetic corpus (140 motions: seven tasks x 20 trials) and its catalogue.

    Generated with the defaults of conf/data/synthetic.yaml (= SyntheticConfig()), segmented and
    tokenised with those of conf/segmentation/default.yaml (= the segmentation defaults).
    n_motions: another size (trials_per_task = ceil(n / 7), the first n kept), e.g. for learning
    curves; trials are the same for every size (trial k of a task depends only on seed, task, k).
    Deterministic: the same seed gives the same corpus, byte for byte in its text and JSON forms.
    """
    data: dict[str, Any] = {"source": "synthetic"}
    if n_motions is not None:
        data["n_motions"] = n_motions
    settings = SegmentationSettings()
    segmented = segment_motions(load_motions(data, seed=seed), settings)
    return build_corpus(segmented, settings.new_catalogue(),
                        meta={"source": "synthetic", "seed": seed, "n_motions": len(segmented)})


def plausibility_row(motion: Motion, seg: SegmentedMotion, *, motion_id: str) -> dict[str, Any]:
    """The plausibility report's row of one motion (:func:`motionlm.motion.plausibility.measure_plausibility`)
    with the share of its time in flight (support intervals ``NONE``) and the number of flight intervals."""
    from motionlm.motion.plausibility import measure_plausibility

    total_s = sum(iv.duration_s for iv in seg.intervals)
    flight = [iv for iv in seg.intervals if iv.support == FLIGHT]
    share = sum(iv.duration_s for iv in flight) / total_s if total_s > 0 else math.nan
    return measure_plausibility(motion, motion_id=motion_id, unsupported_share=share, flight_tokens=len(flight))


def check_strict(row: Mapping[str, Any]) -> None:
    """Raise MotionFormatError naming the motion's file and the values outside the plausible ranges
    (``data.strict=true``); nothing when ``row["warnings"]`` is empty."""
    if row.get("warnings"):
        raise MotionFormatError(f"{row.get('source') or row.get('motion_id')}: implausible motion {row.get('motion_id')!r}: "
                                f"{row['warnings']} (data.strict=true; without it this is a warning in plausibility.csv)")


def plausibility_frame(rows: Sequence[Mapping[str, Any]]) -> pd.DataFrame:
    """The plausibility report (plausibility.csv): one row per motion, the columns
    :data:`motionlm.motion.plausibility.PLAUSIBILITY_COLUMNS`."""
    import pandas as pd

    from motionlm.motion.plausibility import PLAUSIBILITY_COLUMNS

    return pd.DataFrame(list(rows), columns=list(PLAUSIBILITY_COLUMNS))


def plausibility_text(report: pd.DataFrame, *, max_rows: int = 40) -> str:
    """The report as the prepare app prints it: a fixed-width table of the main figures (the first
    ``max_rows`` motions, those with warnings first), then each warning on its own line."""
    import pandas as pd

    cols = ["motion_id", "body_height_m", "floor_offset_m", "floor_tilt_deg", "frame_rate_hz", "unsupported_share",
            "fastest_point", "fastest_speed_m_s", "units", "treadmill"]
    flagged = report["warnings"].fillna("").astype(bool)
    shown = pd.concat([report[flagged], report[~flagged]]).head(max_rows)
    lines = [shown[cols].to_string(index=False, float_format=lambda v: f"{v:.3g}", na_rep="")]
    if len(report) > len(shown):
        lines.append(f"... {len(report) - len(shown)} more motions in plausibility.csv")
    lines += [f"warning: {r.motion_id}: {r.warnings}" for r in report[flagged].itertuples()]
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------------------------
# Table I and checks
# --------------------------------------------------------------------------------------------


def table1(corpus: PoseCorpus) -> pd.DataFrame:
    """The paper's Table I of ``corpus`` beside the paper's: one row per support pose in the paper's
    order (group, support_pose, occurrences, shape_poses, paper_occurrences, paper_shape_poses),
    any other support pose found in its token class's group ('Hands only': LH, RH, LHRH; 'Flight
    (no support)': NONE, :func:`~motionlm.segmentation.taxonomy.support_class`), then 'Total';
    ``attrs`` carries transitions, transitions_ge10, flight_tokens and the paper's totals."""
    stats = corpus.stats()
    other = stats["group"] == "other"
    stats.loc[other, "group"] = [TOKEN_CLASSES[support_class(s)] for s in stats.loc[other, "support_pose"]]
    stats.attrs["flight_tokens"] = int(stats.loc[stats["support_pose"] == FLIGHT, "occurrences"].sum())
    paper_occ = [PAPER_TABLE1.get(s, (np.nan, np.nan))[0] for s in stats["support_pose"]]
    paper_sh = [PAPER_TABLE1.get(s, (np.nan, np.nan))[1] for s in stats["support_pose"]]
    st = stats.assign(paper_occurrences=paper_occ, paper_shape_poses=paper_sh)
    total = st["group"] == "Total"
    st.loc[total, "paper_occurrences"] = PAPER_TOTALS["occurrences"]
    st.loc[total, "paper_shape_poses"] = PAPER_TOTALS["shape_poses"]
    st["paper_occurrences"] = st["paper_occurrences"].astype("Int64")
    st["paper_shape_poses"] = st["paper_shape_poses"].astype("Int64")
    st.attrs.update(stats.attrs)
    st.attrs["paper_transitions"] = PAPER_TOTALS["transitions"]
    st.attrs["paper_transitions_ge10"] = PAPER_TOTALS["transitions_ge10"]
    return st


def table1_markdown(t1: pd.DataFrame) -> str:
    """Table I as Markdown, ours beside the paper's, with the transition counts below."""
    import pandas as pd

    lines = ["| Group | Support pose | Occurrences | Shape poses | Paper occurrences | Paper shape poses |",
             "|---|---|---:|---:|---:|---:|"]
    for _, r in t1.iterrows():
        sup = support_label(r["support_pose"])
        po = "" if pd.isna(r["paper_occurrences"]) else str(int(r["paper_occurrences"]))
        ps = "" if pd.isna(r["paper_shape_poses"]) else str(int(r["paper_shape_poses"]))
        bold = "**" if r["group"] == "Total" else ""
        lines.append(f"| {bold}{r['group']}{bold} | {sup} | {bold}{int(r['occurrences'])}{bold} | "
                     f"{bold}{int(r['shape_poses'])}{bold} | {po} | {ps} |")
    a = t1.attrs
    lines += ["", f"Motions: {a.get('motions')}. Distinct transitions: {a.get('transitions')} "
              f"(paper {a.get('paper_transitions')}); used at least ten times: {a.get('transitions_ge10')} "
              f"(paper {a.get('paper_transitions_ge10')})."]
    if a.get("flight_tokens"):
        lines += ["", f"Flight (no support, tokens {FLIGHT}_<k>): {a['flight_tokens']} tokens; hands-only and flight "
                  "rows are not Table I families (docs/segmentation.md, token classes)."]
    return "\n".join(lines) + "\n"


#: The default corpus's acceptance bars (issues 2 and 9). Mirrored families (LF-LH / RF-RH, ...)
#: agree only in expectation since trials are independent (issue 9: no trial replays another):
#: with 100-200 samples per family their counts differ by up to about 20 % by chance, as the
#: paper's own Table I does (LF 384 vs RF 275: 28 %); 15 % held only while mirror trials were copies.
ACCEPTANCE = {"motions": 140, "support_poses": (2000, 3500), "shape_poses": (60, 200),
              "transitions": (200, 700), "mirror_tolerance": 0.25}


def corpus_summary(corpus: PoseCorpus) -> dict[str, Any]:
    """The figures the acceptance bars are about, and each mirrored pair's relative difference."""
    st = corpus.stats()
    occ = {r["support_pose"]: int(r["occurrences"]) for _, r in st.iterrows() if r["group"] not in ("Total", "other")}
    families = [s for _, sups in TABLE1_GROUPS for s in sups]
    mirror = {}
    for s in families:
        m = mirror_support(s)
        if s < m:  # each mirrored pair once; LFRF and LFRFLHRH are their own mirrors
            a, b = occ.get(s, 0), occ.get(m, 0)
            mirror[f"{s}/{m}"] = abs(a - b) / max(a, b, 1)
    return {
        "motions": len(corpus),
        "support_poses": int(corpus.n_tokens),
        "shape_poses": len(corpus.vocabulary()),
        "transitions": int(st.attrs["transitions"]),
        "transitions_ge10": int(st.attrs["transitions_ge10"]),
        "families_present": sum(1 for s in families if occ.get(s, 0) > 0),
        "occurrences": occ,
        "mirror_rel_diff": mirror,
        "mean_poses_per_motion": float(corpus.n_tokens / max(len(corpus), 1)),
    }


# --------------------------------------------------------------------------------------------
# Outputs
# --------------------------------------------------------------------------------------------


def gait_contacts(motion: Motion, tracks: ContactTracks) -> tuple[dict[str, np.ndarray], str]:
    """The contacts the gait figures are measured on, and which they are: the motion's own complete
    ground truth where it has one (the synthetic generator's schedule: the figures then describe
    the motion itself, not the detector's thresholds), else the detector's tracks (real data;
    partial truth such as force plates that cover part of the walkway does not count)."""
    truth = motion.contacts_truth
    if truth is not None and all(limb in truth for limb in LIMBS) and "contacts_truth_valid" not in motion.meta:
        return {limb: np.asarray(truth[limb]) for limb in LIMBS}, "truth"
    return {limb: np.asarray(tracks.tracks[limb]) for limb in LIMBS}, "detector"


__all__ = [
    "ACCEPTANCE", "MAX_FIT_MOTIONS", "SegmentationSettings", "SyntheticData", "RecordedData", "FolderData", "MotionFile",
    "data_config", "LoadedMotions", "open_motions", "plausibility_row", "check_strict",
    "plausibility_frame", "plausibility_text",
    "SegmentedMotion", "build_corpus", "corpus_summary", "default_corpus", "gait_contacts", "load_motions",
    "segment_and_sample", "segment_motions", "table1", "table1_markdown",
]
