# experiments/walk.py: a receding-horizon walk that re-plans at every pose and where the scene changes.
#   python experiments/walk.py                                  (paper task 1, its default events)
#   python experiments/walk.py replan_every_pose=false          (re-plan only at the events)
#   python experiments/walk.py planner=beam motion=false
#   python experiments/walk.py task=paper_task2 'events=[{at_m: 3.0, kind: window_ends, limb: LH, early_m: 0.5}]'
# Schema and defaults: motionlm.pipeline.schema.WalkApp (events: motionlm.planning.events.SceneEvent,
# kinds window_ends (limb, early_m), window_added (limb, start_m, end_m, surface handrail|table),
# walk_extended (extra_m); each seen when the CoM reaches at_m). Writes walk.md, walk.json,
# plan.json, metrics.json, config.yaml and (motion=true) motion.trc/json/bvh/gif.
defaults:
  - walk_schema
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
    dir: ${paths.root_dir}/outputs/walk/${task.name}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: ${paths.root_dir}/outputs/walk/multirun/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
