# experiments/sweep.py: one model configuration cross-validated = one job; -m sweeps a grid.
#   python experiments/sweep.py -m model.order=2,3,4,5,6 model.smoothing=gt,kn,wb
#   python experiments/sweep.py -m experiment=table2                      (the same grid, as a preset)
#   python experiments/sweep.py -m experiment=table2 hydra/launcher=joblib (all cores)
# Each job writes metrics.json (+ TensorBoard under tb/) into
#   outputs/sweep/<sweep_name>/<overrides>/
# and rewrites the sweep's HParams summary, outputs/sweep/<sweep_name>/tb/ (the hparams that vary):
#   tensorboard --logdir outputs/sweep/<sweep_name>
# so rerunning the same sweep finds the finished jobs and reuses them (no overwrite).
defaults:
  - _self_
  - paths: default
  - model: ngram
  - experiment: null

seed: 0                 # model seed (neural models); fold k uses seed + k
sweep_name: default     # names the sweep folder; a new name starts a fresh sweep
corpus:
  source: default       # default | srilm_text | json | synthetic (motionlm/study/data.py)
  path: null            # the file for srilm_text / json
  seed: ${seed}         # generator seed for default / synthetic
  n_motions: null       # synthetic only
cv:
  n_folds: 5            # the paper: 5-fold cross-validation
  fold_seed: null       # null = SRILM reference rule (motion i in fold i % k)
tensorboard: true       # the job's HParams row under <run dir>/tb + the sweep's summary under <sweep folder>/tb

hydra:
  callbacks:
    exit_code:            # after a multirun: a line per failed job; exit 1 if one failed other than by SRILM's refusal
      _target_: motionlm.study.apps.SweepExitCode
  run:
    dir: outputs/sweep/${sweep_name}/single/${hydra.job.override_dirname}
  sweep:
    dir: outputs/sweep/${sweep_name}
    subdir: ${hydra.job.override_dirname}
  job:
    config:
      override_dirname:
        kv_sep: "="
        item_sep: ","
        exclude_keys: [sweep_name, experiment, tensorboard, corpus.path, hydra.launcher.n_jobs, hydra/launcher,
                       hydra.launcher.timeout_min, hydra.launcher.partition, hydra.launcher.submitit_folder]
