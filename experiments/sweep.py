"""Cross-validate one model configuration per job; ``-m`` sweeps a grid (conf/sweep.yaml).

    python experiments/sweep.py -m model.order=2,3,4,5,6 model.smoothing=gt,kn,wb
    python experiments/sweep.py -m experiment=table2 hydra/launcher=joblib

Each job also fits its configuration on the whole corpus and saves it in ``<job>/model/``, so
``python experiments/plan.py model.from_run=<job>`` plans with it.

Exit status: a job that SRILM refuses to estimate (a zero count-of-count, ...) is a result
(metrics.json ``status: failed`` with SRILM's reason) and exits 0. A bad configuration value
exits 1 with one line. Any other failure of a job (an exception, a bad corpus file) is recorded too
(``failure: error``, the exception's type and message): a single run prints ``sweep failed:
<error>`` and exits 1; in a multirun every job still runs, and at the end (the ``SweepExitCode``
callback of conf/sweep.yaml, in the launching process whatever the launcher) one line per failed
job and a summary are printed, and the exit status is 1 when any job failed for a reason other
than SRILM's.
"""

from __future__ import annotations

import math

import hydra
from omegaconf import DictConfig, OmegaConf

import motionlm.pipeline.schema  # noqa: F401  (the typed configs; $PROJECT_ROOT)
from motionlm.pipeline.jobs import one_line_errors


@hydra.main(version_base="1.3", config_path="../conf", config_name="sweep")
@one_line_errors
def main(cfg: DictConfig) -> float:
    from motionlm._io import atomic_write_text
    from motionlm.pipeline.jobs import cv_app_run, exit_failed, recorded_sweep_job
    from motionlm.study.jobs import FAILURE_ERROR, failure_kind

    run = cv_app_run(cfg, "sweep")  # the HParams summary of outputs/sweep/<sweep_name> is rewritten after each job
    if run is None:
        return math.inf
    outcome = recorded_sweep_job(OmegaConf.to_container(cfg, resolve=True), run.run_dir, sweep_dir=run.sweep_dir)
    if not outcome.reused:
        atomic_write_text(run.run_dir / "config.yaml", OmegaConf.to_yaml(cfg, resolve=True))
    run.report(outcome)
    if not run.multirun and failure_kind(outcome.metrics) == FAILURE_ERROR:
        exit_failed(f"sweep failed: {outcome.metrics.get('error')}")  # a multirun reports at its end (SweepExitCode)
    return outcome.pooled_ppl if outcome.status == "ok" else math.inf


if __name__ == "__main__":
    main()
