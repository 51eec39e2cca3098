"""Scan run directories into the paper's Table II layout (Markdown, CSV, LaTeX, heat map).

    python experiments/compare.py
    python experiments/compare.py 'runs=[outputs/sweep/table2,outputs/train]'
"""

from __future__ import annotations

from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf


@hydra.main(version_base="1.3", config_path="../conf", config_name="compare")
def main(cfg: DictConfig) -> None:
    from motionlm._io import atomic_write_text
    from motionlm.study.apps import compare_runs

    out_dir = Path(HydraConfig.get().runtime.output_dir)
    atomic_write_text(out_dir / "config.yaml", OmegaConf.to_yaml(cfg, resolve=True))
    outputs = compare_runs(OmegaConf.to_container(cfg, resolve=True), out_dir,
                           root_dir=HydraConfig.get().runtime.cwd)
    if outputs.table is not None:
        print(outputs.table.to_markdown())
    print(f"tables and figure written to {out_dir}")


if __name__ == "__main__":
    main()
