# Width-k beam: one batched logprobs call over the whole frontier per step (for neural models).
strategy: beam
width: 16
heuristic: auto
max_heuristic_states: 50000
cell_m: 0.01
context: 3
max_iterations: 1000
time_limit_s: 60.0
