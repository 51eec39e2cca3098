# Every recording in a folder (recursive; formats found by content): docs/readers.md, "A folder".
#   python experiments/prepare.py data=folder data.path=recordings/        (relative to where you run it)
# Schema and defaults: motionlm.prepare.FolderData. An OpenSim X.trc takes X_grf.mot as force plates,
# an MMM motion the model file beside it (or data.mmm_model); files that are no motion (models,
# force plates, README, ...) are listed in skipped.csv with the reason. Other keys, e.g.
#   +data.options.floor_height_m=0.02                     (to every reader that takes it; + adds a key)
#   '++data.options_by_pattern={bvh/*.bvh:{units:in}}'    (to the files matching the glob; strict)
# (globs with characters Hydra's override grammar lacks, e.g. [ab], go into a YAML file of your own:
#  conf/data/mylab.yaml with defaults [folder_schema, _self_] and an options_by_pattern mapping)
#   data.skip_unreadable=true   (a motion file that fails to read is skipped, not fatal)
#   data.strict=true            (an implausible motion, see plausibility.csv, is an error)
defaults:
  - folder_schema
  - _self_
