# Exact A*: admissible DP heuristic (model bound when the model's states are enumerable), no pruning.
strategy: astar
heuristic: auto          # auto | lm | penalty | none
max_heuristic_states: 50000
cell_m: 0.01             # distance cell of the heuristic's dynamic programme
context: 3               # poses of context the model bound conditions on (1..4; more: tighter, slower to build)
max_iterations: 200000
time_limit_s: 60.0
