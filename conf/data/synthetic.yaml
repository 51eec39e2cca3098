# The default corpus: the synthetic supported-walking scene generator (motionlm/motion/synthetic.py).
# Every generator parameter; these are the library defaults (SyntheticConfig()), a test checks it.
# Ranges [low, high] are drawn uniformly per trial. Facts behind them: ../shared/docs/gait-facts.md.
# Build with: SyntheticConfig.from_dict(cfg.data)   (source and n_motions are not generator keys)
source: synthetic
n_motions: null            # null: trials_per_task x tasks (140); n: ceil(n / 7) trials per task, first n kept
trials_per_task: 20        # the paper: 20 trials of each of seven tasks
mirror_pairs: true         # trial 2j+1 replays trial 2j's draws walked the other way (left/right symmetry)
frame_rate_hz: 100.0       # the paper's Vicon rate
stand_start_s: [0.6, 1.0]  # standing, feet side by side, before the first step
stand_end_s: [0.6, 1.0]    # and after the closing step
noise_std_m: 0.002         # marker noise on every tracked point (a few mm) ...
noise_corr_s: 0.03         # ... low-passed over this time (mocap jitter is not white)
tasks:                     # supports: first on the world's +y side, second on -y
  walk: {gait: level, beam: false, supports: []}
  handrail: {gait: supported, beam: false, supports: [handrail]}
  table: {gait: supported, beam: false, supports: [table]}
  beam_handrail: {gait: beam, beam: true, supports: [handrail]}
  beam_table: {gait: beam, beam: true, supports: [table]}
  handrail_table: {gait: supported, beam: false, supports: [handrail, table]}
  beam_handrail_table: {gait: beam_slow, beam: true, supports: [handrail, table]}
gaits:
  level:                   # plain walking: 100-120 steps/min, 0.62-0.75 m steps (1.0-1.5 m/s)
    cadence_steps_per_min: [100.0, 120.0]
    step_length_m: [0.62, 0.75]
    double_support_frac: [0.18, 0.24]   # both double supports per gait cycle (about 10 % each)
    step_width_m: [0.08, 0.14]
    swing_height_m: [0.06, 0.09]        # sole-centre clearance at mid-swing
    trunk_lean_rad: [0.02, 0.06]
    step_jitter_frac: 0.04              # per-step relative jitter of length and duration
  supported:               # level walking using a handrail and/or a table
    cadence_steps_per_min: [90.0, 110.0]
    step_length_m: [0.55, 0.68]
    double_support_frac: [0.22, 0.30]
    step_width_m: [0.08, 0.14]
    swing_height_m: [0.06, 0.09]
    trunk_lean_rad: [0.04, 0.08]
    step_jitter_frac: 0.04
  beam:                    # on the beam: slower (0.4-0.7 m/s), shorter, feet on the beam's line
    cadence_steps_per_min: [65.0, 85.0]
    step_length_m: [0.35, 0.48]
    double_support_frac: [0.30, 0.42]
    step_width_m: [0.0, 0.04]
    swing_height_m: [0.06, 0.09]
    trunk_lean_rad: [0.06, 0.12]
    step_jitter_frac: 0.04
  beam_slow:               # slow walking on the beam with both supports (0.25-0.45 m/s)
    cadence_steps_per_min: [50.0, 65.0]
    step_length_m: [0.30, 0.42]
    double_support_frac: [0.36, 0.50]
    step_width_m: [0.0, 0.04]
    swing_height_m: [0.06, 0.09]
    trunk_lean_rad: [0.08, 0.14]
    step_jitter_frac: 0.04
geometry:
  walk_length_m: [3.5, 4.5]          # start to end position of the feet
  handrail_height_m: [0.86, 0.97]    # top of the rail (building codes)
  handrail_radius_m: 0.02
  handrail_lateral_m: [0.40, 0.48]   # rail axis from the walk line
  table_height_m: [0.72, 0.76]
  table_near_edge_m: [0.32, 0.38]    # near edge of the table top from the walk line
  table_depth_m: 0.6
  beam_height_m: 0.10                # the beam runs the whole walk (and 0.5 m beyond each end)
  beam_width_m: 0.10
  support_start_m: [0.5, 1.1]        # a hand support begins this far after the walk start ...
  support_end_m: [0.5, 1.1]          # ... and ends this far before the walk end
hands:
  reach_forward_m: [0.35, 0.55]      # a grasp lands this far ahead of the shoulder
  release_behind_m: [0.10, 0.30]     # released once the shoulder has passed it by this much
  transfer_swing_frac: [0.45, 0.65]  # a hand move lasts this share of the leg swing it is timed on
  phase_offset_frac: 0.2             # ... and starts this share of that swing after toe-off
  phase_jitter_s: 0.05               # ... plus this much random timing (std): coordinated, not locked
  release_lead_frac: 0.3             # a release may come this many swings before the limit
  ipsilateral_frac: 0.4              # share of hand moves timed on the same-side leg (else the other leg)
  grasp_jitter_m: 0.015              # lateral scatter of grasps on the support
  lift_m: 0.08                       # arc height of a hand move
  contact_offset_m: 0.01             # hand centre above the surface while holding
  edge_margin_m: 0.10                # grasps stay this far inside the support's ends
  swing_gain: 0.14                   # free hand fore-aft offset per metre of foot separation
  table_lean_rad: 0.30               # extra trunk lean while pressing on a table (skeleton only)
body:                                # Winter's anthropometrics (fractions of height), one subject
  subject_height_m: 1.75
  subject_mass_kg: 70.0
  thigh_frac: 0.245
  shank_frac: 0.246
  ankle_frac: 0.039
  foot_frac: 0.152
  upper_arm_frac: 0.188
  forearm_frac: 0.145
  hand_frac: 0.054                   # wrist to hand centre
  hip_half_width_frac: 0.052
  shoulder_half_width_frac: 0.13
  trunk_frac: 0.288                  # hip joints to shoulder joints
  head_frac: 0.10
  toe_off_skip: 0.15                 # swing path = min-jerk from 15 % in: the foot leaves moving ...
  heel_strike_skip: 0.08             # ... to 8 % before its end: it lands still moving a little
  lift_power: 0.6                    # clearance arc sin(pi tau)^0.6: quick lift, firm landing
  knee_flex_m: 0.015                 # standing hip this far below full leg extension
  leg_reach_extra_m: 0.03            # heel rise / toe-off lengthen the leg in double support
  sway_gain: 0.55                    # lateral pelvis shift towards the stance foot
  yaw_gain_rad_per_m: 0.08           # pelvis yaw per metre of fore-aft foot separation
