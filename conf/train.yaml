# Cross-validated neural pose LM:  python experiments/train.py model=lstm   (or model=transformer)
# Grid (multirun): python experiments/train.py -m model=lstm model.d_model=32,64 model.dropout=0.3,0.5 model.lr=0.003,0.01
# Schema and defaults: motionlm.pipeline.schema.TrainApp, the sweep's shape: seed 0 (initial weights,
# dropout, batch order and each fold's validation split; fold k uses seed + k), corpus (source default
# | srilm_text | json | synthetic | prepare, path, seed, n_motions), cv (n_folds 5, fold_seed null),
# tensorboard true, full_model true (the model fitted on the whole corpus, saved in <run>/model/ for
# plan.py model.from_run=<run>).
defaults:
  - train_schema
  - _self_
  - paths: default
  - model: lstm

hydra:
  callbacks:
    exit_code:            # after a multirun: a line per failed job; exit 1 if one failed
      _target_: motionlm.pipeline.jobs.SweepExitCode
  run:
    dir: ${paths.root_dir}/outputs/train/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: ${paths.root_dir}/outputs/train/multirun/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
