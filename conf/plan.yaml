# experiments/plan.py: plan a task with a model; writes plan.md, plan.json, plan.png, metrics.json.
#   python experiments/plan.py task=paper_task1 model=ngram
#   python experiments/plan.py task=paper_task2 planner=best_first
#   python experiments/plan.py task=paper_task3 model=ngram model.arpa=/path/to/lm.arpa
#   python experiments/plan.py task=paper_task1 model=lstm model.checkpoint=/path/to/ckpt.pt planner=beam
defaults:
  - _self_
  - paths: default
  - task: paper_task1
  - planner: astar
  - model: ngram

seed: 0
corpus:
  prepare_dir: null        # a prepare run directory (corpus.json, catalogue.json); null = the default corpus
  seed: ${seed}
translation:
  min_count: 1
  geometric_estimate: false  # true: estimate unseen transitions from the representatives' geometry
figure:
  x_stretch: 3.0

hydra:
  run:
    dir: outputs/plan/${task.name}/${now:%Y-%m-%d_%H-%M-%S}
  job:
    chdir: false
