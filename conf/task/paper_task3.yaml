# The paper's task 3: walk 6 m, both hands 2-4 m.
name: paper_task3
distance_m: 6.0
windows:
  - {limb: LH, start_m: 2.0, end_m: 4.0}
  - {limb: RH, start_m: 2.0, end_m: 4.0}
max_hold_m: {LF: 2.0, RF: 2.0, LH: 1.5, RH: 1.5}
start_token: neutral
end_token: neutral
penalty_per_unused_contact: 2.0
robot_height_m: null
