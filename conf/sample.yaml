# experiments/sample.py: sentences sampled from a model, compared with its corpus.
#   python experiments/sample.py model.from_run=outputs/train/<run> n=1000 seed=0
#   python experiments/sample.py model=ngram temperature=0.7          (the 5-gram WB of the default corpus)
# Schema and defaults: motionlm.pipeline.schema.SampleApp: n 1000, seed 0, temperature 1.0,
# max_length 200, corpus (the sweep's shape; with model.from_run the corpus the model was fitted on),
# figure true. Writes samples.txt, sampling.csv, sampling.md, sampling.png, metrics.json, config.yaml.
defaults:
  - sample_schema
  - _self_
  - paths: default
  - model: ngram

hydra:
  callbacks:
    exit_code:            # after a multirun: a line per job whose configuration was refused (recorded); exit 1
      _target_: motionlm.pipeline.jobs.SweepExitCode
  run:
    dir: ${paths.root_dir}/outputs/sample/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: ${paths.root_dir}/outputs/sample/multirun/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
