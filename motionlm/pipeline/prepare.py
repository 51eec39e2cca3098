"""The prepare job (``experiments/prepare.py``): load the motions a ``data`` config names, segment
them, fit the catalogue, tokenise, and write everything into one run directory.

- :class:`PrepareConfig`: the job's typed config (the schema of conf/prepare.yaml, with the paths).
- :func:`run_prepare`: the job; :func:`write_outputs` and :func:`write_gait_outputs`: its files.
  Every motion is exported (``motions/``: TRC + JSON + index, :mod:`motionlm.motion.export`) and
  its gait measured (``gait.csv``, ``holds.csv``, ``gait.md``, ``gait.png``,
  :mod:`motionlm.motion.gait`), beside real walks (:func:`measure_references`), and checked for
  plausibility (``plausibility.csv``, :mod:`motionlm.motion.plausibility`; ``skipped.csv`` lists
  the files of a folder that were not read, and why).

The stages it calls are in :mod:`motionlm.prepare`.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Iterator, Mapping, Sequence

from motionlm._config import build
from motionlm._io import atomic_write_json, atomic_write_text, provenance
from motionlm.corpus import PoseCorpus
from motionlm.errors import ConfigError
from motionlm.motion.export import contact_intervals_s, export_motions, motion_id_for
from motionlm.motion.gait import acceptance, contact_intervals, gait_by_task_markdown, gait_table, holds, measure_gait, timing_twins
from motionlm.motion.record import Motion
from motionlm.prepare import (ACCEPTANCE, SegmentationSettings, SegmentedMotion, build_corpus, check_strict, corpus_summary,
                              data_config, gait_contacts, open_motions, plausibility_frame, plausibility_row, segment_and_sample,
                              table1, table1_markdown)
from motionlm.segmentation.contacts import ContactTracks, detect_contacts
from motionlm.segmentation.shapes import ShapePoseCatalogue

if TYPE_CHECKING:  # pragma: no cover  (pandas is imported where a table is built: not by the plan app)
    import pandas as pd

log = logging.getLogger(__name__)


@dataclass(frozen=True, kw_only=True)
class GaitReference:
    """A real walk measured beside the corpus in gait.md / gait.png (skipped where absent)."""

    name: str
    path: str
    options: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True, kw_only=True)
class PrepareConfig:
    """The prepare job (conf/prepare.yaml, whose schema this is).

    data: conf/data/*.yaml (:func:`data_config`). seed: the generator's seed. progress: a tqdm
    bar. figures: catalogue.png and timeline.png (of motion ``timeline_motion``). export_motions:
    motions/ (an OpenSim TRC and a JSON per motion, and index.csv). gait_references: real walks
    measured beside the corpus.
    """

    data: Any = field(default_factory=lambda: {"source": "synthetic"})
    segmentation: SegmentationSettings = field(default_factory=SegmentationSettings)
    seed: int = 0
    progress: bool = True
    figures: bool = True
    timeline_motion: int = 0
    export_motions: bool = True
    gait_references: tuple[GaitReference, ...] = ()

    def __post_init__(self) -> None:
        if self.seed < 0:
            raise ConfigError(f"prepare: seed must be a non-negative integer, got {self.seed!r}")
        if self.timeline_motion < 0:
            raise ConfigError(f"prepare: timeline_motion must be a motion index >= 0, got {self.timeline_motion!r}")
        data_config(self.data)



@dataclass(frozen=True, eq=False, kw_only=True)
class PrepareResult:
    """What run_prepare produced: the corpus, the catalogue, the summary, per-stage seconds, the
    plausibility report (one row per motion) and the files of a folder that were skipped."""

    corpus: PoseCorpus
    catalogue: ShapePoseCatalogue
    summary: Mapping[str, Any]
    timings_s: Mapping[str, float]
    out_dir: Path | None
    plausibility: pd.DataFrame | None = None
    skipped: tuple[Any, ...] = ()


def write_outputs(out_dir: str | Path, corpus: PoseCorpus, catalogue: ShapePoseCatalogue, *,
                  config: Mapping[str, Any], seed: int, timings_s: Mapping[str, float] | None = None,
                  timeline: tuple[Motion, ContactTracks, SegmentedMotion] | None = None,
                  figures: bool = True, extra_metrics: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """Every prepare output into ``out_dir``: corpus.txt, corpus.json, catalogue.json,
    translations.csv, table1.md, table1.csv, metrics.json, provenance.json, catalogue.png and
    timeline.png (with ``figures``; the timeline needs ``timeline``). ``extra_metrics`` go into
    metrics.json beside the corpus figures (run_prepare: the gait checks and the export count).
    The Hydra app adds the resolved config. Returns the corpus summary written into metrics.json."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    corpus.to_srilm_text(out / "corpus.txt")
    corpus.to_json(out / "corpus.json")
    catalogue.save(out / "catalogue.json")
    atomic_write_text(out / "translations.csv", corpus.transitions().to_csv(index=False, float_format="%.6f"))
    t1 = table1(corpus)
    atomic_write_text(out / "table1.md", table1_markdown(t1))
    atomic_write_text(out / "table1.csv", t1.to_csv(index=False))
    summary = corpus_summary(corpus)
    prov = provenance(seed)
    metrics = {"schema": 1, "kind": "prepare", "status": "ok", "error": None, "config": dict(config),
               "corpus": summary, "acceptance": ACCEPTANCE, "timings_s": dict(timings_s or {}), "provenance": prov,
               **dict(extra_metrics or {})}
    atomic_write_json(out / "provenance.json", prov)
    if figures:
        from motionlm.viz.catalogue import save_catalogue_figure

        save_catalogue_figure(catalogue, out / "catalogue.png")
        if timeline is not None:
            from motionlm.viz.timeline import plot_timeline
            import matplotlib.pyplot as plt

            motion, tracks, seg = timeline
            tokens = catalogue.classify_samples(seg.samples)
            fig = plot_timeline(tracks, list(seg.intervals), truth=motion.contacts_truth, tokens=tokens,
                                surface_kinds={s.name: s.kind for s in motion.surfaces},
                                title=f"{motion.meta.get('source', '')}: contacts and shape poses")
            fig.savefig(out / "timeline.png", dpi=120)
            plt.close(fig)
    atomic_write_json(out / "metrics.json", metrics)
    return summary


def run_prepare(cfg: Mapping[str, Any], out_dir: str | Path | None, *, progress: bool | None = None) -> PrepareResult:
    """The prepare job: load motions, segment them, fit the catalogue, tokenise, write everything.

    cfg: a plain mapping with ``data`` (conf/data/*.yaml), ``segmentation``
    (conf/segmentation/default.yaml), ``seed``, and optionally ``progress``, ``figures``,
    ``timeline_motion`` (index of the motion drawn in timeline.png). out_dir: where to write
    (None: write nothing). Returns the corpus, catalogue, summary, per-stage timings and the
    plausibility report. A motion outside the plausible ranges is a logged warning (its
    ``warnings`` column), and with ``data.strict`` a MotionFormatError naming its file and value.
    """
    import pandas as pd

    plain = {k: v for k, v in dict(cfg).items() if k != "paths"}
    typed = build(PrepareConfig, plain, where="prepare") if not isinstance(cfg, PrepareConfig) else cfg
    references = [{"name": r.name, "path": r.path, "options": dict(r.options)} for r in typed.gait_references]
    seed = typed.seed
    show = typed.progress if progress is None else progress
    settings = typed.segmentation
    data = dict(plain.get("data") or {"source": "synthetic"})
    timeline_index = typed.timeline_motion
    export = typed.export_motions
    cfg = plain

    timings: dict[str, float] = {"load_s": 0.0, "segment_s": 0.0}
    segmented: list[SegmentedMotion] = []
    keep = None
    strict = bool(getattr(data_config(data), "strict", False))
    loaded = open_motions(data, seed=seed)
    motions, total = loaded.motions, loaded.total
    plaus_rows: list[dict[str, Any]] = []
    bar = None
    if show:
        from tqdm.auto import tqdm

        bar = tqdm(total=total, desc="prepare: generate+segment", unit="motion")
    gait_rows: list[dict] = []
    hold_frames: list[pd.DataFrame] = []
    twin_rows: list[tuple] = []
    t_start = time.perf_counter()

    def processed() -> Iterator[tuple[Motion, dict]]:
        """Each motion segmented and measured, then handed on (with the detector's contact
        intervals) to the exporter: motions stream through, none is kept."""
        nonlocal keep
        while True:
            t0 = time.perf_counter()
            try:
                motion = next(motions)
            except StopIteration:
                return
            t1 = time.perf_counter()
            tracks, seg = segment_and_sample(motion, settings)
            t2 = time.perf_counter()
            timings["load_s"] += t1 - t0
            timings["segment_s"] += t2 - t1
            if len(segmented) == timeline_index:
                keep = (motion, tracks, seg)
            segmented.append(seg)
            contacts, source = gait_contacts(motion, tracks)
            mid = motion_id_for(motion, len(segmented) - 1)
            prow = plausibility_row(motion, seg, motion_id=mid)
            if prow["warnings"]:
                if strict:
                    check_strict(prow)
                log.warning("prepare: %s: %s", mid, prow["warnings"])
            plaus_rows.append(prow)
            row = measure_gait(motion, contacts, motion_id=mid)
            row["contacts_from"] = source
            gait_rows.append(row)
            hold_frames.append(holds(motion, contacts, motion_id=mid))
            twin_rows.append((mid, str(motion.meta.get("task", "")), str(motion.meta.get("direction", "")),
                              contact_intervals(motion, contacts)))
            timings["gait_s"] = timings.get("gait_s", 0.0) + time.perf_counter() - t2
            if bar is not None:
                bar.update(1)
            yield motion, contact_intervals_s(motion.times_s, tracks.tracks)

    index = None
    if out_dir is not None and export:
        index = export_motions(processed(), Path(out_dir) / "motions")
    else:
        for _ in processed():
            pass
    if bar is not None:
        bar.close()
    if not segmented:
        raise ConfigError("prepare: the data config yields no motions")
    t0 = time.perf_counter()
    corpus, catalogue = build_corpus(segmented, settings.new_catalogue(),
                                     meta={"source": data.get("source", "synthetic"), "seed": seed,
                                           "n_motions": len(segmented)})
    timings["catalogue_and_tokens_s"] = time.perf_counter() - t0
    report = plausibility_frame(plaus_rows)
    skipped = tuple(loaded.skipped)
    n_flight = int(report["flight_tokens"].fillna(0).sum())
    if n_flight:
        log.warning("prepare: %d flight tokens (NONE_<k>: no limb in contact) in %d motions; their share of each motion's "
                    "time is plausibility.csv's unsupported_share", n_flight, int((report["flight_tokens"].fillna(0) > 0).sum()))
    if out_dir is None:
        summary = corpus_summary(corpus)
    else:
        t0 = time.perf_counter()
        flat = {"data": data, "segmentation": cfg.get("segmentation"), "seed": seed, "export_motions": export,
                "gait_references": [dict(r) for r in cfg.get("gait_references") or []]}
        timings["prepare_total_s"] = time.perf_counter() - t_start
        gait_summary = write_gait_outputs(out_dir, gait_table(gait_rows),
                                          pd.concat(hold_frames, ignore_index=True) if hold_frames else None,
                                          timing_twins(twin_rows), references=references, settings=settings,
                                          figures=typed.figures)
        atomic_write_text(Path(out_dir) / "plausibility.csv", report.to_csv(index=False, float_format="%.6g"))
        atomic_write_text(Path(out_dir) / "skipped.csv",
                          pd.DataFrame([{"relative_path": k.relative_path, "reason": k.reason} for k in skipped],
                                       columns=["relative_path", "reason"]).to_csv(index=False))
        plaus = {"motions_with_warnings": int(report["warnings"].astype(bool).sum()), "flight_tokens": n_flight,
                 "skipped_files": len(skipped)}
        summary = write_outputs(out_dir, corpus, catalogue, config=flat, seed=seed, timings_s=timings, timeline=keep,
                                figures=typed.figures,
                                extra_metrics={"gait_acceptance": gait_summary,
                                               "exported_motions": 0 if index is None else len(index),
                                               "plausibility": plaus})
        summary = {**summary, "gait_acceptance": gait_summary}
        timings["write_s"] = time.perf_counter() - t0
    timings["total_s"] = time.perf_counter() - t_start
    return PrepareResult(corpus=corpus, catalogue=catalogue, summary=summary, timings_s=timings,
                         out_dir=None if out_dir is None else Path(out_dir), plausibility=report, skipped=skipped)


# --------------------------------------------------------------------------------------------
# Gait outputs
# --------------------------------------------------------------------------------------------


def measure_references(references: Sequence[Mapping[str, Any]], settings: SegmentationSettings) -> tuple[pd.DataFrame | None, list[str]]:
    """The gait figures of each reference recording (contacts from the detector), and a note per
    reference that could not be read (a missing file is skipped with its reason, not an error)."""
    from motionlm.motion.readers import read_motion

    rows, notes = [], []
    for ref in references:
        path = Path(ref["path"])
        if not path.is_file():
            notes.append(f"{ref['name']}: not measured ({path} is absent)")
            continue
        motion = read_motion(path, **ref["options"])
        contacts, source = gait_contacts(motion, detect_contacts(motion, settings.contacts))
        row = measure_gait(motion, contacts, motion_id=ref["name"])
        row["contacts_from"] = source
        rows.append(row)
    return (gait_table(rows) if rows else None), notes


def write_gait_outputs(out_dir: str | Path, per_motion: pd.DataFrame, holds_df: pd.DataFrame | None,
                       twins: Sequence[Mapping[str, Any]], *, references: Sequence[Mapping[str, Any]] = (),
                       settings: SegmentationSettings | None = None, figures: bool = True) -> list[dict[str, Any]]:
    """gait.csv (per motion), holds.csv (per hand hold), gait.md (per task beside the literature
    and the reference walks, with the acceptance checks) and gait.png. Returns the checks."""
    out = Path(out_dir)
    ref_df, notes = measure_references(references, settings or SegmentationSettings())
    atomic_write_text(out / "gait.csv", per_motion.to_csv(index=False, float_format="%.6g"))
    if holds_df is not None:
        atomic_write_text(out / "holds.csv", holds_df.to_csv(index=False, float_format="%.6g"))
    checks = acceptance(per_motion, holds_df, list(twins))
    md = gait_by_task_markdown(per_motion, holds_df, ref_df, twins=list(twins))
    if notes:
        md += "\n" + "\n".join(f"- {n}" for n in notes) + "\n"
    atomic_write_text(out / "gait.md", md)
    if figures:
        from motionlm.viz.gait import plot_gait

        plot_gait(per_motion, holds_df, out / "gait.png", reference_df=ref_df,
                  title=f"gait of {len(per_motion)} motions (contacts: {', '.join(sorted(set(per_motion['contacts_from'])))})")
    return [{k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in c.items()} for c in checks]


__all__ = ["GaitReference", "PrepareConfig", "PrepareResult", "run_prepare", "write_outputs", "measure_references",
           "write_gait_outputs"]
