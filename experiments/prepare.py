"""The prepare job: motions -> contacts -> support poses -> shape-pose catalogue -> PoseCorpus.

    python experiments/prepare.py                  (default synthetic corpus, seed 0)
    python experiments/prepare.py data=kit_mmm     (real recordings)
    python experiments/prepare.py data=folder data.path=DIR   (every recording in a folder)

Writes corpus.txt, corpus.json, catalogue.json, translations.csv, table1.md/.csv, metrics.json,
catalogue.png, timeline.png, config.yaml (resolved), provenance.json, motions/ (every motion as TRC +
JSON, and index.csv), gait.csv, holds.csv, gait.md, gait.png, plausibility.csv (printed) and
skipped.csv into its run directory.
All logic is in motionlm.pipeline.prepare.run_prepare. Plan on this corpus with
``python experiments/plan.py corpus.source=prepare corpus.path=<run dir>``.
"""

from __future__ import annotations

import hydra
from omegaconf import DictConfig

import motionlm.pipeline.schema  # noqa: F401  (the typed configs; $PROJECT_ROOT)
from motionlm.pipeline.jobs import one_line_errors


@hydra.main(version_base="1.3", config_path="../conf", config_name="prepare")
@one_line_errors
def main(cfg: DictConfig) -> None:
    from motionlm.pipeline.jobs import start_app_run
    from motionlm.pipeline.prepare import run_prepare
    from motionlm.prepare import plausibility_text

    started = start_app_run(cfg, "prepare")
    if started is None:  # a multirun job's bad configuration, recorded as its failure
        return
    _, run_dir, plain = started
    result = run_prepare({k: v for k, v in plain.items() if k != "paths"}, run_dir)
    s = result.summary
    print(plausibility_text(result.plausibility), end="")
    for k in result.skipped:
        print(f"skipped {k.relative_path}: {k.reason}")
    print(f"{run_dir}: {s['motions']} motions, {s['support_poses']} support poses, {s['shape_poses']} shape poses, "
          f"{s['transitions']} transitions ({result.timings_s['total_s']:.1f} s)")
    failed = [c["name"] for c in s.get("gait_acceptance", []) if c.get("ok") is False]
    if failed:
        print(f"gait checks outside their bounds (see gait.md): {'; '.join(failed)}")


if __name__ == "__main__":
    main()
