# experiments/plan.py: plan a task with a model; writes plan.md, plan.json, plan.png, metrics.json.
#   python experiments/plan.py task=paper_task1 model=ngram
#   python experiments/plan.py task=paper_task2 planner=best_first
#   python experiments/plan.py task=paper_task3 model.from_run=outputs/train/<run>   (a trained model)
#   python experiments/plan.py task=paper_task3 model=ngram model.arpa=/path/to/lm.arpa
#   python experiments/plan.py task=paper_task1 model=lstm model.checkpoint=/path/to/model.pt planner=beam
#   python experiments/plan.py task=paper_task1 motion=true   (+ motion.trc/json/bvh/gif: the whole-body motion)
# Schema and defaults: motionlm.pipeline.schema.PlanApp: seed 0, corpus (the sweep's shape; source
# prepare with path = a prepare run directory gives its corpus and catalogue), translation
# (min_count 1, geometric_estimate false), figure.enabled true (false: no plan.png, and no
# matplotlib import: about 1 s less per run), figure.x_stretch 3.0, tensorboard true, motion false.
# Tasks: paper_task1..3 (motionlm/paper.py) or conf/task/<name>.yaml (see conf/task/README.md).
defaults:
  - plan_schema
  - _self_
  - paths: default
  - task: paper_task1
  - planner: astar
  - model: ngram

hydra:
  callbacks:
    exit_code:            # after a multirun: a line per job whose configuration was refused (recorded); exit 1
      _target_: motionlm.pipeline.jobs.SweepExitCode
  run:
    dir: ${paths.root_dir}/outputs/plan/${task.name}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: ${paths.root_dir}/outputs/plan/multirun/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
