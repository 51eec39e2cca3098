# experiments/prepare.py: motions -> contacts -> support poses -> shape poses -> PoseCorpus.
#   python experiments/prepare.py                       (the default synthetic corpus, seed 0)
#   python experiments/prepare.py seed=3 data.trials_per_task=4
#   python experiments/prepare.py data=kit_mmm          (real recordings; see conf/data/)
# Writes into its run directory: corpus.txt, corpus.json, catalogue.json, translations.csv,
# table1.md, table1.csv, metrics.json, catalogue.png, timeline.png, config.yaml, provenance.json,
# motions/ (index.csv, <motion_id>.trc, <motion_id>.json: every motion exported), gait.csv,
# holds.csv, gait.md and gait.png (the gait analysis of every motion, beside real walks).
defaults:
  - paths: default
  - data: synthetic
  - segmentation: default
  - _self_

seed: 0               # generator seed (synthetic data)
progress: true        # tqdm progress bar
figures: true         # catalogue.png and timeline.png
timeline_motion: 0    # index of the motion drawn in timeline.png
export_motions: true  # motions/: OpenSim TRC + JSON (surfaces, detected contacts) per motion, and index.csv
gait_references:      # real walks measured beside the corpus in gait.md / gait.png (skipped where absent)
  - name: KIT 395
    path: ${paths.shared_dir}/data/real/kit-mmm/walking_medium01_motion395.xml
    options:
      model: ${paths.shared_dir}/data/real/kit-mmm/mmm_model_winter.xml
  - name: OpenSim walk
    path: ${paths.shared_dir}/data/real/opensim/rajagopal_walk.trc
    options:
      grf: ${paths.shared_dir}/data/real/opensim/rajagopal_walk_grf.mot

hydra:
  run:
    dir: outputs/prepare/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: outputs/prepare/multirun/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
