"""The project's main job (make reproduce): every table and figure of the paper, and more, in one
run directory with report.md (conf/reproduce.yaml).

    python experiments/reproduce.py
    python experiments/reproduce.py experiment=learning_curve

The best Table II model is saved in ``<run>/model/``: ``python experiments/plan.py
model.from_run=<run>`` plans with it.
"""

from __future__ import annotations

from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf

import motionlm.pipeline.schema  # noqa: F401  (the typed configs; $PROJECT_ROOT)
from motionlm.pipeline.jobs import one_line_errors


@hydra.main(version_base="1.3", config_path="../conf", config_name="reproduce")
@one_line_errors
def main(cfg: DictConfig) -> None:
    import torch

    from motionlm._io import atomic_write_text
    from motionlm.pipeline.jobs import app_config
    from motionlm.pipeline.reproduce import run_reproduce

    app_config(cfg, "reproduce")
    torch.manual_seed(cfg.seed)  # nn.Module initialisers draw from the global generator
    run_dir = Path(HydraConfig.get().runtime.output_dir)
    atomic_write_text(run_dir / "config.yaml", OmegaConf.to_yaml(cfg, resolve=True))
    result = run_reproduce(OmegaConf.to_container(cfg, resolve=True), run_dir)
    print(f"report: {result.report_path}")


if __name__ == "__main__":
    main()
