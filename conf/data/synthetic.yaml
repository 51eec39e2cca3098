# The default corpus: the synthetic supported-walking generator (motionlm/motion/synthetic/).
# Every generator parameter at its library default (SyntheticConfig(); a test checks it). Units are in
# the names. Ranges [low, high] are drawn uniformly per trial; lengths of the gait classes are for
# body.subject_height_m and scale with other subjects' heights. Facts: ../shared/docs/gait-facts.md;
# what each key does: the docstrings of motionlm/motion/synthetic/config.py and docs/corpus.md.
# Build with: SyntheticConfig.from_dict(cfg.data)   (source and n_motions are not generator keys)
source: synthetic
n_motions: null            # null: trials_per_task x tasks (140); n: ceil(n / 7) trials per task, first n kept
trials_per_task: 20   # the paper: 20 trials of each of seven tasks
mirror_pairs: false   # opt-in: trial 2j+1 replays trial 2j's draws walked the other way (kept in one CV fold)
subject_heights_m: []   # []: one subject (body.subject_height_m); e.g. [1.55, 1.75, 1.95]: trials cycle over these subjects
frame_rate_hz: 100.0   # the paper's Vicon rate
stand_start_s: [0.6, 1.0]
stand_end_s: [0.6, 1.0]
noise_std_m: 0.002   # noise on the IK targets (the skeleton stays rigid)
noise_corr_s: 0.03
tasks:
  walk: {gait: "level", beam: false, supports: []}
  handrail: {gait: "supported", beam: false, supports: ["handrail"]}
  table: {gait: "supported", beam: false, supports: ["table"]}
  beam_handrail: {gait: "beam", beam: true, supports: ["handrail"]}
  beam_table: {gait: "beam", beam: true, supports: ["table"]}
  handrail_table: {gait: "supported", beam: false, supports: ["handrail", "table"]}
  beam_handrail_table: {gait: "beam_slow", beam: true, supports: ["handrail", "table"]}
gaits:
  level:
    cadence_steps_per_min: [100.0, 120.0]
    step_length_m: [0.62, 0.7]
    double_support_frac: [0.2, 0.26]
    step_width_m: [0.08, 0.14]
    step_width_sd_m: 0.018
    swing_height_m: [0.06, 0.09]
    swing_lateral_arc_m: 0.01
    trunk_lean_rad: [0.02, 0.06]
    com_speed_swing_frac: [0.05, 0.09]
    com_bob_m: [0.034, 0.044]
    arm_swing_scale: 1.0
    step_jitter_frac: 0.03
  supported:
    cadence_steps_per_min: [90.0, 110.0]
    step_length_m: [0.55, 0.66]
    double_support_frac: [0.22, 0.3]
    step_width_m: [0.08, 0.14]
    step_width_sd_m: 0.018
    swing_height_m: [0.06, 0.09]
    swing_lateral_arc_m: 0.01
    trunk_lean_rad: [0.04, 0.08]
    com_speed_swing_frac: [0.05, 0.09]
    com_bob_m: [0.028, 0.042]
    arm_swing_scale: 0.5
    step_jitter_frac: 0.03
  beam:
    cadence_steps_per_min: [65.0, 85.0]
    step_length_m: [0.35, 0.48]
    double_support_frac: [0.3, 0.42]
    step_width_m: [0.0, 0.02]
    step_width_sd_m: 0.004
    swing_height_m: [0.06, 0.09]
    swing_lateral_arc_m: 0.05
    trunk_lean_rad: [0.06, 0.12]
    com_speed_swing_frac: [0.06, 0.12]
    com_bob_m: [0.015, 0.03]
    arm_swing_scale: 0.4
    step_jitter_frac: 0.03
  beam_slow:
    cadence_steps_per_min: [50.0, 65.0]
    step_length_m: [0.3, 0.42]
    double_support_frac: [0.36, 0.5]
    step_width_m: [0.0, 0.02]
    step_width_sd_m: 0.004
    swing_height_m: [0.06, 0.09]
    swing_lateral_arc_m: 0.05
    trunk_lean_rad: [0.08, 0.14]
    com_speed_swing_frac: [0.06, 0.12]
    com_bob_m: [0.01, 0.025]
    arm_swing_scale: 0.3
    step_jitter_frac: 0.03
geometry:
  walk_length_m: [3.0, 4.0]
  handrail_height_m: [0.86, 0.97]
  handrail_radius_m: 0.02
  handrail_lateral_m: [0.4, 0.48]
  table_height_m: [0.72, 0.76]
  table_near_edge_m: [0.3, 0.36]
  table_depth_m: 0.6
  beam_height_m: 0.1
  beam_width_m: 0.1
  beam_tandem_gap_m: [0.24, 0.3]
  support_start_m: [0.6, 1.2]
  support_end_m: [0.6, 1.2]
  support_stagger_m: 0.15
hands:
  grasp_reach_frac: [0.74, 0.82]
  release_reach_frac: [0.85, 0.91]
  move_swing_frac: [0.45, 0.7]
  phase_offset_frac: 0.2
  phase_jitter_s: 0.05
  ipsilateral_frac: 0.4
  min_hold_s: 0.2
  event_gap_s: 0.07
  grasp_jitter_m: 0.015
  table_inset_m: 0.06
  lift_m: 0.08
  contact_offset_m: 0.01
  edge_margin_m: 0.1
  swing_amplitude_rad: 0.2
  elbow_flex_rad: 0.3
  shoulder_rest_rad: 0.05
posture:
  base_reach_frac: 0.7
  max_pelvis_drop_m: 0.1
  max_side_lean_rad: 0.35
  max_extra_lean_rad: 0.45
  ramp_m: 0.8
body:
  subject_height_m: 1.75
  subject_mass_kg: 70.0
  thigh_frac: 0.245
  shank_frac: 0.246
  ankle_frac: 0.039
  foot_frac: 0.152
  upper_arm_frac: 0.188
  forearm_frac: 0.145
  hand_frac: 0.054
  hip_half_width_frac: 0.052
  shoulder_half_width_frac: 0.12
  trunk_frac: 0.288
  head_frac: 0.1
  toe_off_skip: 0.15
  heel_strike_skip: 0.08
  lift_power: 0.6
  knee_flex_m: 0.04
  leg_reach_margin_m: 0.008
  max_heel_rise_rad: 0.5
  max_toe_rise_rad: 0.35
  pelvis_smooth_s: 0.16
  sway_gain: 0.35
  yaw_gain_rad_per_m: 0.08
