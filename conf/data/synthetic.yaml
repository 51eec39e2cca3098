# The default corpus: the synthetic supported-walking generator (motionlm/motion/synthetic/).
# Schema and defaults: motionlm.prepare.SyntheticData = motionlm.motion.synthetic.SyntheticConfig
# (every generator parameter, units in the names, docs/corpus.md) + source: synthetic + n_motions
# (null: trials_per_task x tasks = 140; n: ceil(n / 7) trials per task, first n kept).
# Facts behind the defaults: ../shared/docs/gait-facts.md. Override any key, e.g.
#   python experiments/prepare.py data.trials_per_task=4 data.gaits.level.step_length_m=[0.6,0.7]
# Ranges [low, high] are drawn uniformly per trial.
defaults:
  - synthetic_schema
  - _self_
