# experiments/prepare.py: motions -> contacts -> support poses -> shape poses -> PoseCorpus.
#   python experiments/prepare.py                       (the default synthetic corpus, seed 0)
#   python experiments/prepare.py seed=3 data.trials_per_task=4
#   python experiments/prepare.py data=kit_mmm          (real recordings; see conf/data/)
# Schema and defaults: motionlm.pipeline.schema.PrepareApp (motionlm.prepare.PrepareConfig): seed 0
# (the generator's), progress true (tqdm), figures true (catalogue.png, timeline.png of motion
# timeline_motion 0), export_motions true (motions/: OpenSim TRC + JSON per motion, and index.csv),
# gait_references (real walks measured beside the corpus in gait.md / gait.png; skipped where absent).
# Writes into its run directory: corpus.txt, corpus.json, catalogue.json, translations.csv,
# table1.md, table1.csv, metrics.json, catalogue.png, timeline.png, config.yaml, provenance.json,
# motions/, gait.csv, holds.csv, gait.md, gait.png, plausibility.csv (printed) and skipped.csv.
#   python experiments/prepare.py data=folder data.path=DIR   (every recording in a folder, conf/data/folder.yaml)
defaults:
  - prepare_schema
  - paths: default
  - data: synthetic
  - segmentation: default
  - _self_

gait_references:
  - name: KIT 395
    path: ${paths.shared_dir}/data/real/kit-mmm/walking_medium01_motion395.xml
    options:
      model: ${paths.shared_dir}/data/real/kit-mmm/mmm_model_winter.xml
  - name: OpenSim walk
    path: ${paths.shared_dir}/data/real/opensim/rajagopal_walk.trc
    options:
      grf: ${paths.shared_dir}/data/real/opensim/rajagopal_walk_grf.mot

hydra:
  callbacks:
    exit_code:            # after a multirun: a line per job whose configuration was refused (recorded); exit 1
      _target_: motionlm.pipeline.jobs.SweepExitCode
  run:
    dir: ${paths.root_dir}/outputs/prepare/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: ${paths.root_dir}/outputs/prepare/multirun/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
