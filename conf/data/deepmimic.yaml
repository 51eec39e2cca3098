# DeepMimic clips retargeted from mocap (../shared/data/real/deepmimic): walk, crawl, get-up.
# Read with motionlm.motion.readers.read_motions(cfg.data.motions, cfg.data.options)
defaults:
  - recorded_schema
  - _self_

source: deepmimic
motions:
  - path: ${paths.shared_dir}/data/real/deepmimic/humanoid3d_walk.txt
  - path: ${paths.shared_dir}/data/real/deepmimic/humanoid3d_crawl.txt
  - path: ${paths.shared_dir}/data/real/deepmimic/humanoid3d_getup_facedown.txt
options:
  knee_contacts: true         # the knees count as contact points of the legs (LF/knee, RF/knee)
  floor_height_m: 0.0
