# Real OpenSim marker data with force plates (../shared/data/real/opensim): the Rajagopal walk.
# The MOT file gives Motion.contacts_truth (vertical force > grf_threshold_n, resampled to the
# TRC frames); meta["contacts_truth_valid"] marks the frames where that truth is known (the
# plates cover only part of the walkway). Read with
#   motionlm.motion.readers.read_motions(cfg.data.motions, cfg.data.options)
defaults:
  - recorded_schema
  - _self_

source: opensim
motions:
  - path: ${paths.shared_dir}/data/real/opensim/rajagopal_walk.trc
    options:
      grf: ${paths.shared_dir}/data/real/opensim/rajagopal_walk_grf.mot
options:
  grf_threshold_n: 20.0
  body_frame: pelvis          # pelvis (L.ASIS - R.ASIS) | walking (mean pelvis velocity)
  hand_offset_m: 0.08         # hand centre beyond the wrist marker, along elbow -> wrist
  floor_height_m: 0.0
