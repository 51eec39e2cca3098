# Segmentation settings: contacts -> support poses -> shape poses (motionlm.segmentation).
# The paper publishes no thresholds; these are assumptions validated against the force plates of
# ../shared/data/real/opensim/rajagopal_walk* (docs/segmentation.md gives the measured figures).
# Build the library objects with:
#   ContactConfig.from_dict(cfg.segmentation.contacts)
#   segment_support(motion, tracks, **cfg.segmentation.support)
#   ShapePoseCatalogue(**cfg.segmentation.catalogue)
contacts:
  feet:
    surfaces: [floor, beam]       # surface kinds a foot may stand on
    enter_distance_m: 0.03        # enter contact: distance below this ...
    enter_speed_m_s: 0.5          # ... and speed below this
    leave_distance_m: 0.05        # leave contact: distance above this ...
    leave_speed_m_s: 1.0          # ... or speed above this (hysteresis in between)
    max_offset_m: 0.06            # largest marker offset the calibration may subtract
  hands:
    surfaces: [handrail, table, floor]
    enter_distance_m: 0.04
    enter_speed_m_s: 0.3
    leave_distance_m: 0.07
    leave_speed_m_s: 0.6
    max_offset_m: 0.15            # a planted DeepMimic wrist hovers 10-15 cm above the floor
  speed_window_s: 0.03            # centred moving average of the point speed
  min_contact_duration_s: 0.06    # shorter contacts are dropped
  min_gap_duration_s: 0.06        # shorter gaps between two contacts are filled
  calibrate_offsets: true         # subtract each point's resting distance (marker offset)
  offset_percentile: 10.0         # percentile of the distance over slow frames used as offset
support:
  min_duration_s: 0.05            # shorter support intervals merge into a neighbour
  unsupported: keep               # keep | merge: intervals without a foot (flight, hands only)
catalogue:
  method: code                    # code (paper: front/near/behind per extremity) | cluster
  foot_near_m: 0.12               # |x| <= this along the forward axis is "near" (feet)
  hand_near_m: 0.15               # the same for the hands
  min_count: 3                    # samples a code (or cluster) needs to become a shape pose (1: every code seen)
  max_clusters: 12                # method cluster: largest k per support pose
  cluster_radius_m: 0.12          # method cluster: smallest k with mean distance to medoid <= this
  random_state: 0                 # method cluster: seed of the k-medoids generator
  unseen_support: error           # error | unk (map an unseen support pose to <support>_0)
