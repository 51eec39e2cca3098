"""Cross-validated pose LM (neural by default): python experiments/train.py model=lstm|transformer

A grid is a multirun:  python experiments/train.py -m model=lstm model.d_model=32,64 \
    model.dropout=0.3,0.5 model.lr=0.003,0.01
The same job as a sweep's (motionlm.pipeline.jobs.train_job: metrics.json, tb/, fold<k>/), then the
configuration fitted on the whole corpus and saved in ``<run>/model/`` (model.pt, model.json):
``python experiments/plan.py model.from_run=<run> planner=beam`` plans with it. Runs go to
outputs/train/<time>/ (a multirun to outputs/train/multirun/<time>/<n>/) from any working directory.
Exit status 1 on a bad configuration value or a failed job (one line saying why).
"""

from __future__ import annotations

import math

import hydra
from omegaconf import DictConfig, OmegaConf

import motionlm.pipeline.schema  # noqa: F401  (the typed configs; $PROJECT_ROOT)
from motionlm.pipeline.jobs import one_line_errors


@hydra.main(version_base="1.3", config_path="../conf", config_name="train")
@one_line_errors
def main(cfg: DictConfig) -> float:
    from motionlm._io import atomic_write_text
    from motionlm.pipeline.jobs import cv_app_run, exit_failed, recorded_sweep_job, train_job
    from motionlm.study.jobs import FAILURE_ERROR, failure_kind

    run = cv_app_run(cfg, "train")  # a multirun's folder gets the grid's HParams summary, rewritten after each job
    if run is None:
        return math.inf
    atomic_write_text(run.run_dir / "config.yaml", OmegaConf.to_yaml(cfg, resolve=True))
    plain = OmegaConf.to_container(cfg, resolve=True)
    outcome = recorded_sweep_job({k: v for k, v in plain.items() if k != "paths"}, run.run_dir, job=train_job,
                                 sweep_dir=run.sweep_dir)  # a failure is recorded; a multirun goes on
    run.report(outcome)
    if not run.multirun and (outcome.status != "ok" or failure_kind(outcome.metrics) == FAILURE_ERROR):
        exit_failed(f"train failed: {outcome.metrics.get('error')}")
    return outcome.pooled_ppl if outcome.status == "ok" else math.inf  # the sweeper minimises pooled CV perplexity


if __name__ == "__main__":
    main()
