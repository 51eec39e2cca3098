"""5-fold cross-validated neural pose LM: python experiments/train.py model=lstm|transformer

A grid is a multirun:  python experiments/train.py -m model=lstm model.d_model=32,64 \
    model.dropout=0.3,0.5 model.lr=0.003,0.01
All logic is in motionlm.study.apps.train_job (the sweep's job, motionlm.study.jobs.run_cv_job);
this app composes the config and writes the resolved config beside metrics.json in the Hydra run
directory.
"""

from __future__ import annotations

import math
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf


@hydra.main(version_base="1.3", config_path="../conf", config_name="train")
def main(cfg: DictConfig) -> float:
    from hydra.types import RunMode

    from motionlm._io import atomic_write_text
    from motionlm.study.apps import tensorboard_sweep_dir, train_job

    hc = HydraConfig.get()
    run_dir = Path(hc.runtime.output_dir)
    atomic_write_text(run_dir / "config.yaml", OmegaConf.to_yaml(cfg, resolve=True))
    plain = OmegaConf.to_container(cfg, resolve=True)
    # a multirun's folder gets the grid's HParams summary (tensorboard --logdir <that folder>), rewritten after each job
    sweep_dir = tensorboard_sweep_dir(run_dir, Path(hc.runtime.cwd, hc.sweep.dir), multirun=hc.mode == RunMode.MULTIRUN)
    outcome = train_job({k: v for k, v in plain.items() if k != "paths"}, run_dir, sweep_dir=sweep_dir)
    print(f"{run_dir}: {outcome.status} pooled ppl {outcome.pooled_ppl:.4f}{' (reused)' if outcome.reused else ''}")
    return outcome.pooled_ppl if outcome.status == "ok" else math.inf  # the sweeper minimises pooled CV perplexity


if __name__ == "__main__":
    main()
