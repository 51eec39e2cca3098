# Real KIT MMM recordings (../shared/data/real/kit-mmm, see its PROVENANCE.md): motion 395 (legacy
# layout, a straight walk) and the standing wave (MMM 2.0). Read with
#   motionlm.motion.readers.read_motions(cfg.data.motions, cfg.data.options)
# Each motion: a path and optional per-file reader options; `options` go to every file.
defaults:
  - recorded_schema
  - _self_

source: kit_mmm
motions:
  - path: ${paths.shared_dir}/data/real/kit-mmm/walking_medium01_motion395.xml
    options: {}
  - path: ${paths.shared_dir}/data/real/kit-mmm/wave_left01.mmm2.xml
    options: {}
options:
  # the MMM reference model: the files name ../../Models/Winter/mmm.xml, which is not shipped
  model: ${paths.shared_dir}/data/real/kit-mmm/mmm_model_winter.xml
  subject_height_m: null      # null: the file's <ModelProcessorConfig><Height>
  floor_height_m: 0.0
