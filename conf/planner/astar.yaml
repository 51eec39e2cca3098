# Exact A*: admissible DP heuristic (the model bound when the model's states are enumerable), no
# pruning. Schema and defaults: motionlm.planning.options.AStarOptions (heuristic auto | lm |
# penalty | none, max_heuristic_states 50000, cell_m 0.01, context 3 (1..4: tighter, slower to
# build), max_iterations 200000, time_limit_s 60).
defaults:
  - astar_schema
  - _self_
