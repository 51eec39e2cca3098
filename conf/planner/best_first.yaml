# Algorithm 1 of the paper: best-first over paths with periodic pruning. Schema and defaults:
# motionlm.planning.options.BestFirstOptions (prune_period 10, prune_thresh_m 0.25; the paper gives
# no values, these plan all three paper tasks in seconds, docs/planning.md; prune_period 0 =
# exhaustive; merge_states false; max_iterations 200000, time_limit_s 60).
defaults:
  - best_first_schema
  - _self_
