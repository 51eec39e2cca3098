"""Plan a task with a model: python experiments/plan.py task=paper_task1 model=ngram [planner=astar|best_first|beam]

Models: model=ngram (estimated on the corpus; model.arpa=PATH loads an ARPA file), model=lstm
model.checkpoint=PATH, or ``model.from_run=DIR``: the model a train, sweep-job or reproduce run
fitted on its whole corpus and saved (DIR/model/model.json). The corpus (translations, catalogue):
``corpus`` in the sweep's shape (``corpus.source=prepare corpus.path=DIR`` reads a prepare run's
corpus.json and catalogue.json); with from_run, the corpus the model was fitted on. Writes plan.md,
plan.json, plan.png (not with ``figure.enabled=false``, which also spares matplotlib's import),
metrics.json, config.yaml into the Hydra run directory; ``motion=true`` also
the plan's synthesised whole-body motion: motion.trc, motion.json (with plan_tokens and
resegmented_tokens), motion.bvh and motion.gif (metrics.json gets its closed-loop figures); a task without
``max_slip_m`` is then planned with motionlm.pipeline.plan.MOTION_MAX_SLIP_M (printed, and in metrics.json's
``notes``), so that each held limb's poses agree on where its contact is. A bad configuration
value exits 1 with one line. A failed plan (no plan found: budget exhausted, end unreachable, ...)
still writes its run directory (metrics.json with ``status: failed`` and the reason), prints
``plan failed: <reason>: <message>`` and exits 1.
"""

from __future__ import annotations

import hydra
from omegaconf import DictConfig

import motionlm.pipeline.schema  # noqa: F401  (the typed configs; $PROJECT_ROOT)
from motionlm.pipeline.jobs import one_line_errors


@hydra.main(version_base="1.3", config_path="../conf", config_name="plan")
@one_line_errors
def main(cfg: DictConfig) -> float | None:
    from motionlm._io import atomic_write_json
    from motionlm.pipeline.jobs import exit_failed, plan_inputs, start_app_run
    from motionlm.pipeline.plan import motion_task, plan_motion_inputs, run_plan, write_plan_motion
    from motionlm.planning.plan import Plan

    started = start_app_run(cfg, "plan")
    if started is None:  # a multirun job's bad configuration, recorded as its failure
        return None
    typed, run_dir, plain = started
    task, note = typed.task, None
    if typed.motion:
        scorer, translation, catalogue, used, durations_s = plan_motion_inputs(plain)
        task, note = motion_task(task)
        if note:
            print(note)
    else:
        scorer, translation, catalogue, used = plan_inputs(plain)
    metrics = run_plan(task=task, scorer=scorer, translation=translation, planner_cfg=typed.planner,
                       run_dir=run_dir, model_kind=str(used.get("kind")), config=plain, seed=typed.seed,
                       representatives=catalogue.representatives_ if catalogue is not None else None,
                       skeletons=catalogue.skeletons_ if catalogue is not None else None,
                       x_stretch=typed.figure.x_stretch, figure=typed.figure.enabled, tensorboard=typed.tensorboard,
                       model=used, notes=[note] if note else ())
    if typed.motion and metrics["status"] == "ok":
        metrics["motion"] = write_plan_motion(plan_result=Plan.read_json(run_dir / "plan.json"), task=task,
                                              translation=translation, catalogue=catalogue, durations_s=durations_s,
                                              run_dir=run_dir)
        atomic_write_json(run_dir / "metrics.json", metrics)
        print(f"motion: token accuracy {metrics['motion']['token_accuracy']:.3f}, support poses "
              f"{'exact' if metrics['motion']['support_exact'] else 'DIFFER'} -> motion.trc/json/bvh/gif")
    print(f"{typed.task.name}: {metrics['status']} score={metrics.get('score')} -> {run_dir}")
    if metrics["status"] != "ok":
        exit_failed(f"plan failed: {metrics.get('reason')}: {metrics.get('error')}")
    return float(metrics["score"])


if __name__ == "__main__":
    main()
