# experiments/sweep.py: one model configuration cross-validated = one job; -m sweeps a grid.
#   python experiments/sweep.py -m model.order=2,3,4,5,6 model.smoothing=gt,kn,wb
#   python experiments/sweep.py -m experiment=table2                      (the same grid, as a preset)
#   python experiments/sweep.py -m experiment=table2 hydra/launcher=joblib (all cores)
# Schema and defaults: motionlm.pipeline.schema.SweepApp: seed 0 (neural models: fold k uses seed + k),
# sweep_name default, corpus (source default | srilm_text | json | synthetic | prepare, path, seed,
# n_motions), cv (n_folds 5, fold_seed null = SRILM's rule: motion i in fold i % k), tensorboard true,
# full_model true (also fit on the whole corpus and save it in <job>/model/: plan.py model.from_run=<job>).
# Each job writes metrics.json (+ TensorBoard under tb/) into
#   outputs/sweep/<sweep_name>/<overrides>/
# and rewrites the sweep's HParams summary, outputs/sweep/<sweep_name>/tb/ (the hparams that vary):
#   tensorboard --logdir outputs/sweep/<sweep_name>
# so rerunning the same sweep finds the finished jobs and reuses them (no overwrite).
defaults:
  - sweep_schema
  - _self_
  - paths: default
  - model: ngram
  - experiment: null

hydra:
  callbacks:
    exit_code:            # after a multirun: a line per failed job; exit 1 if one failed other than by SRILM's refusal
      _target_: motionlm.pipeline.jobs.SweepExitCode
  run:
    dir: ${paths.root_dir}/outputs/sweep/${sweep_name}/single/${hydra.job.override_dirname}
  sweep:
    dir: ${paths.root_dir}/outputs/sweep/${sweep_name}
    subdir: ${hydra.job.override_dirname}
  job:
    config:
      override_dirname:
        kv_sep: "="
        item_sep: ","
        exclude_keys: [sweep_name, experiment, tensorboard, corpus.path, hydra.launcher.n_jobs, hydra/launcher,
                       hydra.launcher.timeout_min, hydra.launcher.partition, hydra.launcher.submitit_folder]
