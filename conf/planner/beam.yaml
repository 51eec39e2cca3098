# Width-k beam: one batched logprobs call over the whole frontier per step (for neural models).
# Schema and defaults: motionlm.planning.options.BeamOptions (width 16, the A* heuristic options,
# max_iterations 1000, time_limit_s 60).
defaults:
  - beam_schema
  - _self_
