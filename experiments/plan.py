"""Plan a task with a model: python experiments/plan.py task=paper_task1 model=ngram [planner=astar|best_first|beam]

Models: model=ngram (estimated on the corpus; model.arpa=PATH loads an ARPA file), model=lstm
model.checkpoint=PATH. The corpus and catalogue: corpus.prepare_dir=DIR (corpus.json,
catalogue.json of a prepare run) or the default synthetic corpus. Writes plan.md, plan.json,
plan.png, metrics.json, config.yaml into the Hydra run directory.
"""

from __future__ import annotations

from pathlib import Path

import hydra
from omegaconf import DictConfig, OmegaConf


def load_inputs(cfg: DictConfig):
    """(corpus, catalogue or None, scorer, model kind) for the config."""
    from motionlm.corpus import PoseCorpus
    from motionlm.lm.factory import fit_scorer, load_scorer

    if cfg.corpus.prepare_dir:
        d = Path(str(cfg.corpus.prepare_dir))
        corpus = PoseCorpus.from_json(d / "corpus.json")
        catalogue = None
        if (d / "catalogue.json").exists():
            from motionlm.segmentation.shapes import ShapePoseCatalogue

            catalogue = ShapePoseCatalogue.load(d / "catalogue.json")
    else:
        from motionlm.prepare import default_corpus

        corpus, catalogue = default_corpus(int(cfg.corpus.seed))
    model_cfg = OmegaConf.to_container(cfg.model, resolve=True)
    if model_cfg.get("arpa") or model_cfg.get("checkpoint"):
        scorer = load_scorer(model_cfg)
    else:
        scorer = fit_scorer(model_cfg, corpus.token_lists(), seed=int(cfg.seed))
    return corpus, catalogue, scorer, str(model_cfg["kind"])


@hydra.main(version_base="1.3", config_path="../conf", config_name="plan")
def main(cfg: DictConfig) -> float:
    from hydra.core.hydra_config import HydraConfig

    from motionlm._io import atomic_write_text, provenance
    from motionlm.planning.run import run_plan
    from motionlm.planning.task import Task
    from motionlm.planning.translation import TranslationModel

    run_dir = Path(HydraConfig.get().runtime.output_dir)
    atomic_write_text(run_dir / "config.yaml", OmegaConf.to_yaml(cfg, resolve=True) +
                      "# provenance: " + str(provenance(int(cfg.seed))) + "\n")
    corpus, catalogue, scorer, kind = load_inputs(cfg)
    reps = catalogue.representatives_ if catalogue is not None else None
    skeletons = catalogue.skeletons_ if catalogue is not None else None
    translation = TranslationModel(min_count=int(cfg.translation.min_count),
                                   geometric_estimate=bool(cfg.translation.geometric_estimate)).fit(
        corpus, representatives=reps if cfg.translation.geometric_estimate else None)
    task = Task.from_config(OmegaConf.to_container(cfg.task, resolve=True))
    metrics = run_plan(task=task, scorer=scorer, translation=translation,
                       planner_cfg=OmegaConf.to_container(cfg.planner, resolve=True), run_dir=run_dir,
                       model_kind=kind, config=OmegaConf.to_container(cfg, resolve=True), seed=int(cfg.seed),
                       representatives=reps, skeletons=skeletons, x_stretch=float(cfg.figure.x_stretch))
    plan = metrics.get("plan") or {}
    print(f"{task.name}: {metrics['status']} score={plan.get('score')} -> {run_dir}")
    return float(plan.get("score") or float("-inf"))


if __name__ == "__main__":
    main()
