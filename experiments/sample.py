"""Sample pose sentences from a model: python experiments/sample.py model.from_run=DIR n=1000 seed=0

Writes samples.txt (SRILM text), sampling.csv (model, js_support_families, js_tokens,
unseen_transition_share, impossible_share, mean_length, corpus_mean_length), sampling.md,
sampling.png, metrics.json and config.yaml into outputs/sample/<time>/. Without model.from_run the
model of conf/model (model=ngram|lstm|transformer) is fitted on ``corpus``. A bad configuration
value exits 1 with one line.
"""

from __future__ import annotations

import hydra
from omegaconf import DictConfig

import motionlm.pipeline.schema  # noqa: F401  (the typed configs; $PROJECT_ROOT)
from motionlm.pipeline.jobs import one_line_errors


@hydra.main(version_base="1.3", config_path="../conf", config_name="sample")
@one_line_errors
def main(cfg: DictConfig) -> None:
    from motionlm.pipeline.jobs import start_app_run
    from motionlm.pipeline.sample import run_sample

    started = start_app_run(cfg, "sample")
    if started is None:  # a multirun job's bad configuration, recorded as its failure
        return
    _, run_dir, plain = started
    m = run_sample({k: v for k, v in plain.items() if k != "paths"}, run_dir)
    row = m["sampling"]
    print(f"{m['n']} sentences from {row['model']}: JS(support poses) {row['js_support_families']:.4f}, "
          f"unseen transitions {row['unseen_transition_share']:.4f}, impossible {row['impossible_share']:.4f}, "
          f"mean length {row['mean_length']:.1f} (corpus {row['corpus_mean_length']:.1f}) -> {run_dir}")


if __name__ == "__main__":
    main()
