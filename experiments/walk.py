"""A receding-horizon walk: python experiments/walk.py [task=paper_task1] [planner=astar|beam] [events=...]

Plans the task, executes it pose by pose, re-plans from the current state at every pose
(``replan_every_pose``) and wherever the scene changes (``events``: a handrail ends early, a table
appears, the walk grows; see conf/walk.yaml), and writes walk.md (the executed sequence, the
re-planning table), walk.json, plan.json (the executed walk), metrics.json, config.yaml and, with
``motion=true`` (the default), the executed walk's whole-body motion: motion.trc, motion.json,
motion.bvh and motion.gif (the events written and marked); with motion=true the walk is planned
with the slip limit max_slip_m = 0.25 m where the task sets none, as plan.py motion=true does
(said on stdout and in metrics.json's ``notes``). Model and corpus as in
experiments/plan.py. A bad configuration value exits 1 with one line; a walk that cannot go on
(no plan, or a scene change the current state cannot live with) still writes its run directory,
prints ``walk failed: <reason>: <message>`` and exits 1.
"""

from __future__ import annotations

import hydra
from omegaconf import DictConfig

import motionlm.pipeline.schema  # noqa: F401  (the typed configs; $PROJECT_ROOT)
from motionlm.pipeline.jobs import one_line_errors


@hydra.main(version_base="1.3", config_path="../conf", config_name="walk")
@one_line_errors
def main(cfg: DictConfig) -> None:
    from motionlm.pipeline.jobs import exit_failed, start_app_run
    from motionlm.pipeline.plan import motion_task, plan_motion_inputs
    from motionlm.pipeline.walk import run_walk, write_walk

    started = start_app_run(cfg, "walk")
    if started is None:  # a multirun job's bad configuration, recorded as its failure
        return
    typed, run_dir, plain = started
    scorer, translation, catalogue, used, durations_s = plan_motion_inputs(plain)
    task, note = motion_task(typed.task) if typed.motion else (typed.task, None)
    if note:
        print(note)
    result = run_walk(task, scorer, translation, events=typed.events, planner_cfg=typed.planner,
                      replan_every_pose=typed.replan_every_pose,
                      representatives=catalogue.representatives_ if catalogue is not None else None,
                      skeletons=catalogue.skeletons_ if catalogue is not None else None)
    metrics = write_walk(result, run_dir, scorer=scorer, translation=translation, catalogue=catalogue,
                         durations_s=durations_s, motion=typed.motion, animation=typed.animation,
                         events=typed.events, config=plain, seed=typed.seed, model=used, notes=[note] if note else ())
    t = metrics["timing"]
    for e in metrics["events"]:
        print(f"event at pose {e['pose']} ({e['position_m']:.2f} m): {e['text']}")
    print(f"{typed.task.name}: walk {metrics['status']}, {metrics['n_poses']} poses, score {metrics['score']}; "
          f"{t['replans']} re-plans, median {t['replan_ms_median']} ms (scene change {t['scene_change_ms_median']} ms)"
          f" -> {run_dir}")
    if "motion" in metrics:
        print(f"motion: token accuracy {metrics['motion']['token_accuracy']:.3f}, support poses "
              f"{'exact' if metrics['motion']['support_exact'] else 'DIFFER'} -> motion.trc/json/bvh/gif")
    if metrics["status"] != "ok":
        exit_failed(f"walk failed: {metrics.get('reason')}: {metrics.get('error')}")


if __name__ == "__main__":
    main()
