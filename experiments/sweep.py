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
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf

import motionlm.pipeline.schema  # noqa: F401  (the typed configs; $PROJECT_ROOT)


@hydra.main(version_base="1.3", config_path="../conf", config_name="sweep")
def main(cfg: DictConfig) -> float:
    from hydra.types import RunMode

    from motionlm._io import atomic_write_text
    from motionlm.pipeline.jobs import app_config, exit_failed, recorded_sweep_job, tensorboard_sweep_dir
    from motionlm.study.jobs import FAILURE_ERROR, failure_kind

    hc = HydraConfig.get()
    run_dir = Path(hc.runtime.output_dir)
    multirun = hc.mode == RunMode.MULTIRUN
    if app_config(cfg, "sweep", run_dir=run_dir, multirun=multirun) is None:
        print(f"{run_dir}: failed (configuration error)")
        return math.inf
    # the HParams summary of outputs/sweep/<sweep_name> (tensorboard --logdir that folder) is rewritten after each job
    sweep_dir = tensorboard_sweep_dir(run_dir, Path(hc.runtime.cwd, hc.sweep.dir), multirun=multirun)
    outcome = recorded_sweep_job(OmegaConf.to_container(cfg, resolve=True), run_dir, sweep_dir=sweep_dir)
    if not outcome.reused:
        atomic_write_text(run_dir / "config.yaml", OmegaConf.to_yaml(cfg, resolve=True))
    print(f"{run_dir}: {outcome.status} pooled ppl {outcome.pooled_ppl:.4f}{' (reused)' if outcome.reused else ''}")
    if not multirun and failure_kind(outcome.metrics) == FAILURE_ERROR:
        exit_failed(f"sweep failed: {outcome.metrics.get('error')}")  # a multirun reports at its end (SweepExitCode)
    return outcome.pooled_ppl if outcome.status == "ok" else math.inf


if __name__ == "__main__":
    main()
