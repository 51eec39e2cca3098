"""Cross-validate one model configuration per job; ``-m`` sweeps a grid (conf/sweep.yaml).

    python experiments/sweep.py -m model.order=2,3,4,5,6 model.smoothing=gt,kn,wb
    python experiments/sweep.py -m experiment=table2 hydra/launcher=joblib
"""

from __future__ import annotations

import math
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf


@hydra.main(version_base="1.3", config_path="../conf", config_name="sweep")
def main(cfg: DictConfig) -> float:
    from hydra.types import RunMode

    from motionlm._io import atomic_write_text
    from motionlm.study.apps import sweep_job, tensorboard_sweep_dir

    hc = HydraConfig.get()
    run_dir = Path(hc.runtime.output_dir)
    # the HParams summary of outputs/sweep/<sweep_name> (tensorboard --logdir that folder) is rewritten after each job
    sweep_dir = tensorboard_sweep_dir(run_dir, Path(hc.runtime.cwd, hc.sweep.dir), multirun=hc.mode == RunMode.MULTIRUN)
    outcome = sweep_job(OmegaConf.to_container(cfg, resolve=True), run_dir, sweep_dir=sweep_dir)
    if not outcome.reused:
        atomic_write_text(run_dir / "config.yaml", OmegaConf.to_yaml(cfg, resolve=True))
    print(f"{run_dir}: {outcome.status} pooled ppl {outcome.pooled_ppl:.4f}{' (reused)' if outcome.reused else ''}")
    return outcome.pooled_ppl if outcome.status == "ok" else math.inf


if __name__ == "__main__":
    main()
