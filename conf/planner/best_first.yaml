# Algorithm 1 of the paper: best-first over paths with periodic pruning. prune_period: 0 = exhaustive.
strategy: best_first
prune_period: 10           # the paper gives no values; 10 and 0.25 m plan all three paper tasks in seconds (docs/planning.md)
prune_thresh_m: 0.25
max_iterations: 200000
time_limit_s: 60.0
