# The paper's task 2: walk 8 m, right hand 1-3 m, left hand 4-6 m.
name: paper_task2
distance_m: 8.0
windows:
  - {limb: RH, start_m: 1.0, end_m: 3.0}
  - {limb: LH, start_m: 4.0, end_m: 6.0}
max_hold_m: {LF: 2.0, RF: 2.0, LH: 1.5, RH: 1.5}
start_token: neutral
end_token: neutral
penalty_per_unused_contact: 2.0
robot_height_m: null
