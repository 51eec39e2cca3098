# The paper's task 1 (Section V): walk 6 m, right-hand supports (a handrail/table) from 1 m to 3 m.
name: paper_task1
distance_m: 6.0
windows:
  - {limb: RH, start_m: 1.0, end_m: 3.0}
max_hold_m: {LF: 2.0, RF: 2.0, LH: 1.5, RH: 1.5}
start_token: neutral      # the neutral double-foot pose, feet side by side (resolved from the catalogue)
end_token: neutral
penalty_per_unused_contact: 2.0
robot_height_m: null      # set to scale the learned translations by robot_height_m / subject_height_m
