# Segmentation settings: contacts -> support poses -> shape poses (motionlm.segmentation).
# Schema and defaults: motionlm.prepare.SegmentationSettings: contacts (ContactConfig: feet on
# floor/beam enter 0.03 m / 0.5 m/s, leave 0.05 m / 1.0 m/s, offset <= 0.06 m; hands on
# handrail/table/floor enter 0.04 m / 0.3 m/s, leave 0.07 m / 0.6 m/s, offset <= 0.15 m; speed window
# 0.03 s; contacts and gaps shorter than 0.06 s dropped / filled; marker offsets calibrated at the
# 10th percentile), support (SupportSettings: min_duration_s 0.05, unsupported keep) and catalogue
# (CatalogueParams: method code, foot_near_m 0.12, hand_near_m 0.15, min_count 3, max_clusters 12,
# cluster_radius_m 0.12, random_state 0, unseen_support error).
# The paper publishes no thresholds; these are assumptions validated against the force plates of
# ../shared/data/real/opensim/rajagopal_walk* (docs/segmentation.md gives the measured figures).
