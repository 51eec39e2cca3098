"""Scan run directories into the paper's Table II layout (Markdown, CSV, LaTeX, heat map).

    python experiments/compare.py
    python experiments/compare.py 'runs=[outputs/sweep/table2,outputs/train]'

metrics.json's ``best_run`` names the best finished run; plan with the model it saved:
``python experiments/plan.py model.from_run=<best_run.run_dir>`` (the command is printed).
"""

from __future__ import annotations

from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf

import motionlm.pipeline.schema  # noqa: F401  (the typed configs; $PROJECT_ROOT)
from motionlm.pipeline.jobs import one_line_errors


@hydra.main(version_base="1.3", config_path="../conf", config_name="compare")
@one_line_errors
def main(cfg: DictConfig) -> None:
    from motionlm._io import atomic_write_text
    from motionlm.pipeline.jobs import app_config, compare_runs

    app_config(cfg, "compare")
    out_dir = Path(HydraConfig.get().runtime.output_dir)
    atomic_write_text(out_dir / "config.yaml", OmegaConf.to_yaml(cfg, resolve=True))
    outputs = compare_runs(OmegaConf.to_container(cfg, resolve=True), out_dir, root_dir=cfg.paths.root_dir)
    if outputs.table is not None:
        print(outputs.table.to_markdown())
    for verdict in outputs.verdicts.values():
        if verdict:
            print(verdict)
    print(f"tables and figure written to {out_dir}")
    best = outputs.best_run
    if best is not None:
        print(f"best run: {best['label']} ({cfg.value} {best[str(cfg.value)]:.4f}) in {best['run_dir']}")
        if best["saved_model"]:
            # quoted: a sweep job's folder name holds '=' and ',' (Hydra's override grammar)
            print(f"plan with it: python experiments/plan.py 'model.from_run=\"{best['run_dir']}\"'")


if __name__ == "__main__":
    main()
