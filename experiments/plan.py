"""Plan a task with a model: python experiments/plan.py task=paper_task1 model=ngram [planner=astar|best_first|beam]

Models: model=ngram (estimated on the corpus; model.arpa=PATH loads an ARPA file), model=lstm
model.checkpoint=PATH. The corpus and catalogue: corpus.prepare_dir=DIR (corpus.json,
catalogue.json of a prepare run) or the default synthetic corpus. Writes plan.md, plan.json,
plan.png, metrics.json, config.yaml into the Hydra run directory. A failed plan (no plan found:
budget exhausted, end unreachable, ...) still writes its run directory (metrics.json with
``status: failed`` and the reason), prints ``plan failed: <reason>: <message>`` and exits 1.
"""

from __future__ import annotations

from pathlib import Path

import hydra
from omegaconf import DictConfig, OmegaConf


@hydra.main(version_base="1.3", config_path="../conf", config_name="plan")
def main(cfg: DictConfig) -> float:
    from hydra.core.hydra_config import HydraConfig

    from motionlm._io import atomic_write_text, provenance
    from motionlm.planning.run import run_plan
    from motionlm.planning.task import Task
    from motionlm.study.apps import exit_failed, model_description, plan_inputs

    run_dir = Path(HydraConfig.get().runtime.output_dir)
    atomic_write_text(run_dir / "config.yaml", OmegaConf.to_yaml(cfg, resolve=True) +
                      "# provenance: " + str(provenance(int(cfg.seed))) + "\n")
    plain = OmegaConf.to_container(cfg, resolve=True)
    scorer, translation, catalogue, kind = plan_inputs(plain)
    task = Task.from_config(plain["task"])
    metrics = run_plan(task=task, scorer=scorer, translation=translation, planner_cfg=plain["planner"],
                       run_dir=run_dir, model_kind=kind, config=plain, seed=int(cfg.seed),
                       representatives=catalogue.representatives_ if catalogue is not None else None,
                       skeletons=catalogue.skeletons_ if catalogue is not None else None,
                       x_stretch=float(cfg.figure.x_stretch), model=model_description(plain["model"], scorer))
    print(f"{task.name}: {metrics['status']} score={metrics.get('score')} -> {run_dir}")
    if metrics["status"] != "ok":
        exit_failed(f"plan failed: {metrics.get('reason')}: {metrics.get('error')}")
    return float(metrics["score"])


if __name__ == "__main__":
    main()
