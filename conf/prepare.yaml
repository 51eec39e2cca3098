# experiments/prepare.py: motions -> contacts -> support poses -> shape poses -> PoseCorpus.
#   python experiments/prepare.py                       (the default synthetic corpus, seed 0)
#   python experiments/prepare.py seed=3 data.trials_per_task=4
#   python experiments/prepare.py data=kit_mmm          (real recordings; see conf/data/)
# Writes into its run directory: corpus.txt, corpus.json, catalogue.json, translations.csv,
# table1.md, table1.csv, metrics.json, catalogue.png, timeline.png, config.yaml, provenance.json.
defaults:
  - paths: default
  - data: synthetic
  - segmentation: default
  - _self_

seed: 0               # generator seed (synthetic data)
progress: true        # tqdm progress bar
figures: true         # catalogue.png and timeline.png
timeline_motion: 0    # index of the motion drawn in timeline.png

hydra:
  run:
    dir: outputs/prepare/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: outputs/prepare/multirun/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
