"""5-fold cross-validated neural pose LM: python experiments/train.py model=lstm|transformer

A grid is a multirun:  python experiments/train.py -m model=lstm model.d_model=32,64 \
    model.dropout=0.3,0.5 model.lr=0.003,0.01
All logic is in motionlm.lm.neural.job.train_job; this app composes the config, reads the
corpus and writes the resolved config beside metrics.json in the Hydra run directory.
"""

from __future__ import annotations

from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf

from motionlm._io import atomic_write_text
from motionlm.corpus import PoseCorpus
from motionlm.errors import ConfigError
from motionlm.lm.neural.job import train_job


def load_corpus(spec: str, *, seed: int) -> PoseCorpus:
    """'default' (motionlm.prepare.default_corpus), an SRILM text file (.txt) or a PoseCorpus JSON."""
    if spec == "default":
        try:
            from motionlm.prepare import default_corpus
        except ImportError as exc:
            raise ConfigError("corpus=default needs motionlm.prepare.default_corpus, which is not importable "
                              f"({exc}); pass corpus=PATH to an SRILM text or PoseCorpus JSON file") from exc
        return default_corpus(seed)[0]
    path = Path(spec)
    return PoseCorpus.from_json(path) if path.suffix == ".json" else PoseCorpus.from_srilm_text(path)


@hydra.main(version_base="1.3", config_path="../conf", config_name="train")
def main(cfg: DictConfig) -> float:
    out_dir = Path(HydraConfig.get().runtime.output_dir)
    atomic_write_text(out_dir / "config.yaml", OmegaConf.to_yaml(cfg, resolve=True))
    plain = OmegaConf.to_container(cfg, resolve=True)
    corpus = load_corpus(str(plain["corpus"]), seed=int(plain["corpus_seed"]))
    metrics = train_job(corpus, {k: v for k, v in plain.items() if k != "paths"}, out_dir)
    pooled = metrics["pooled"]
    return float(pooled["ppl"]) if pooled else float("inf")  # the sweeper minimises pooled CV perplexity


if __name__ == "__main__":
    main()
