"""experiments/sample.py: sentences sampled from a model, compared with real pose sentences.

    python experiments/sample.py model.from_run=DIR n=1000 seed=0 [temperature=1.0]

Writes into its run directory ``samples.txt`` (SRILM text, one sentence per line), ``sampling.csv``
(one row per model, columns :data:`motionlm.study.sampling.SAMPLING_COLUMNS`), ``sampling.md``,
``sampling.png`` (support-pose shares and sentence lengths beside the corpus's) and metrics.json.
The reference sentences are the corpus the model was fitted on (a saved run's whole corpus): a
model that merely copied its training text would score 0 here, so read the divergences beside the
reproduce job's, which compares fold-0 models with fold 0's held-out motions.
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping, Sequence

import pandas as pd

from motionlm._io import atomic_write_json, atomic_write_text, provenance
from motionlm.lm.sampling import sample, write_samples
from motionlm.lm.scoring import Scorer
from motionlm.study.compare import frame_to_markdown
from motionlm.study.sampling import SAMPLING_COLUMNS, distributions, sampling_stats


def sample_models(models: Mapping[str, Scorer], reference: Sequence[Sequence[str]], train: Sequence[Sequence[str]],
                  out_dir: str | Path, *, n: int, seed: int, temperature: float = 1.0, max_length: int = 200,
                  figure: bool = True, reference_label: str = "held-out corpus") -> pd.DataFrame:
    """Sample ``n`` sentences from every model (seed ``seed``) and write samples(.<label>).txt,
    sampling.csv/.md and sampling.png into ``out_dir``; returns the table."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rows, dists = [], {}
    for i, (label, scorer) in enumerate(models.items()):
        sents = sample(scorer, n, seed=seed, temperature=temperature, max_length=max_length)
        name = "samples.txt" if len(models) == 1 else f"samples.{_slug(label)}.txt"
        write_samples(sents, out / name)
        rows.append(sampling_stats(label, sents, reference, train))
        dists[label] = distributions(sents)
    table = pd.DataFrame(rows, columns=SAMPLING_COLUMNS)
    atomic_write_text(out / "sampling.csv", table.to_csv(index=False))
    ref_stats = sampling_stats(reference_label, reference, reference, train)
    atomic_write_text(out / "sampling.md", frame_to_markdown(table) + (
        f"\n{n} sentences per model, seed {seed}, temperature {temperature:g}; reference: {reference_label} "
        f"({len(reference)} sentences, whose own impossible-succession share is {ref_stats['impossible_share']:.4f} "
        f"and unseen-transition share {ref_stats['unseen_transition_share']:.4f}). JS: Jensen-Shannon divergence "
        "(bits) of support-pose and shape-pose distributions; impossible: a hand released while a hand grasps in "
        "one step, both feet lifted at once, a support pose the training corpus never shows, or no support.\n"))
    if figure:
        from motionlm.viz.sampling import sampling_figure

        sampling_figure(distributions(reference), dists, out / "sampling.png", reference_label=reference_label)
    return table


def _slug(label: str) -> str:
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in label).strip("_") or "model"


def run_sample(cfg: Mapping, run_dir: str | Path) -> dict:
    """The sample app on a resolved conf/sample.yaml: the model (:func:`~motionlm.pipeline.jobs.model_inputs`),
    its samples compared with its corpus; writes metrics.json."""
    from motionlm.pipeline.jobs import model_inputs

    scorer, corpus, _catalogue, used = model_inputs(cfg)
    sents = corpus.token_lists()
    desc = {**dict(used), **dict(used.get("config") or {})}
    label = str(desc.get("kind", "model"))
    if label == "ngram" and desc.get("order"):
        label = f"{desc['order']}-gram {desc.get('smoothing', '')}".strip()
    table = sample_models({label: scorer}, sents, sents, run_dir, n=int(cfg["n"]), seed=int(cfg["seed"]),
                          temperature=float(cfg["temperature"]), max_length=int(cfg["max_length"]),
                          figure=bool(cfg.get("figure", True)), reference_label="training corpus")
    row = table.iloc[0].to_dict()
    metrics = {"kind": "sample", "status": "ok", "model": used, "n": int(cfg["n"]), "seed": int(cfg["seed"]),
               "temperature": float(cfg["temperature"]), "sampling": row,
               "files": ["samples.txt", "sampling.csv", "sampling.md"] + (["sampling.png"] if cfg.get("figure", True) else []),
               "config": dict(cfg), "provenance": provenance(int(cfg["seed"]))}
    atomic_write_json(Path(run_dir) / "metrics.json", metrics)
    return metrics


__all__ = ["sample_models", "run_sample"]
