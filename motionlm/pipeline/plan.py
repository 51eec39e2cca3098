"""The library side of ``experiments/plan.py``: plan one task and write the run directory.

Writes ``plan.md`` (Table III), ``plan.json``, ``plan.png`` (Fig. 5 style) and ``metrics.json``
(a plan's schema, :func:`plan_metrics`; ``status: failed`` with the reason when no plan was found).
With ``motion=true`` the app also writes the plan's whole-body motion (:func:`write_plan_motion`:
``motion.trc``, ``motion.json``, ``motion.bvh``, ``motion.gif``; its inputs: :func:`plan_motion_inputs`),
and plans with the slip limit :data:`MOTION_MAX_SLIP_M` when the task sets none (:func:`motion_task`;
metrics.json's ``notes`` and the app's output say so).
"""

from __future__ import annotations

import dataclasses
from dataclasses import asdict
from pathlib import Path
from typing import Mapping, Sequence

from motionlm._io import atomic_write_json, atomic_write_text, provenance
from motionlm.errors import ConfigError, NoPlanFound
from motionlm.lm.scoring import Scorer
from motionlm.planning.plan import Plan
from motionlm.planning.options import planner_options
from motionlm.planning.search import plan
from motionlm.planning.task import Task
from motionlm.planning.translation import TranslationModel
from motionlm.planning.validate import validate

#: version of a plan's metrics.json (:func:`plan_metrics`)
PLAN_METRICS_SCHEMA = 1

#: the slip limit (m, ``Task.max_slip_m``) ``motion=true`` plans with when the task sets none: the
#: largest spread of a held contact's implied world x that the synthesis turns into a motion
#: reading back as the plan (docs/planning.md, "Plans the body can execute": at 0.25 m the three
#: paper tasks and 50 random tasks with 1.5 m hand holds come back exactly; paper tasks 1 and 2
#: keep their plans, task 3's changes)
MOTION_MAX_SLIP_M = 0.25


def motion_task(task: Task) -> tuple[Task, str | None]:
    """The task ``motion=true`` plans: ``task`` itself when it sets ``max_slip_m``, else a copy
    with :data:`MOTION_MAX_SLIP_M`, and the note saying so (None when nothing changed): a plan
    with motion=true can then differ from one without it."""
    if task.max_slip_m is not None:
        return task, None
    return dataclasses.replace(task, max_slip_m=MOTION_MAX_SLIP_M), (
        f"motion=true: planned with max_slip_m={MOTION_MAX_SLIP_M} m (the task sets none), so that every held "
        "limb's poses agree on where its contact is; the plan may differ from the one without motion=true "
        "(set task.max_slip_m to choose the limit)")


def run_plan(*, task: Task, scorer: Scorer, translation: TranslationModel, planner_cfg: Mapping,
             run_dir: str | Path, model_kind: str, config: Mapping | None = None, seed: int = 0,
             representatives: Mapping | None = None, skeletons: Mapping | None = None,
             x_stretch: float = 3.0, figure: bool = True, tensorboard: bool = True,
             model: Mapping | None = None, notes: Sequence[str] = ()) -> dict:
    """Plan ``task``; write plan.md/json/png and metrics.json into ``run_dir``; return the metrics.

    metrics.json is a plan's record (:func:`plan_metrics`): ``status`` is ``"failed"`` when no plan
    was found (:class:`~motionlm.errors.NoPlanFound`: budget exhausted, end unreachable, ...), with
    the message in ``error`` and the planner's ``reason``; the app turns that into a non-zero exit.

    model: the model as actually used (``motionlm.pipeline.jobs.model_description``); default
    ``{"kind": model_kind}``.

    figure: draw plan.png (False: no figure, and matplotlib is not imported). With ``tensorboard``,
    ``run_dir/tb`` gets the plan figure (when drawn) and the plan's score, iterations and distance
    as hparams, so ``tensorboard --logdir outputs/`` compares plans side by side.

    representatives, skeletons: the catalogue's ``representatives_`` (resolve a 'neutral' start or
    end, draw the poses; with ``task.max_slip_m``, the slip constraint's geometry) and ``skeletons_``
    (draw full skeletons where the catalogue has them). notes: lines for metrics.json's ``notes``
    (what the app changed in the task, :func:`motion_task`); absent when empty.
    """
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    if representatives is not None:
        task = task.resolve_neutral(representatives)
    strategy, options = planner_options(planner_cfg)
    result: Plan | None = None
    error = reason = None
    try:
        result = plan(task, scorer, translation, strategy=strategy, representatives=representatives,
                      skeletons=skeletons, **options)
    except NoPlanFound as exc:
        error, reason = str(exc), exc.reason
        result = exc.best_partial
    summary = None
    if result is not None:
        violations = validate(result, task, translation=translation, scorer=scorer, representatives=representatives,
                              skeletons=skeletons) if result.complete else []
        result.save_json(run_dir / "plan.json")
        atomic_write_text(run_dir / "plan.md", f"# {task.name or 'task'} ({strategy})\n\n" + result.to_markdown())
        if figure:
            from motionlm.viz.plan import plan_figure  # matplotlib: about a second of import

            plan_figure(result, task, representatives=representatives, skeletons=skeletons,
                        path=run_dir / "plan.png", x_stretch=x_stretch)
        summary = {
            "complete": result.complete, "tokens": list(result.tokens), "n_poses": len(result.tokens),
            "score": result.score, "log10_prob": result.log10_prob, "penalty": result.penalty,
            "distance_m": result.distance_m, "valid": not violations, "violations": violations,
            "stats": asdict(result.stats),
        }
    metrics = plan_metrics(task=task, strategy=strategy, options=options, summary=summary,
                           model=dict(model) if model is not None else {"kind": model_kind},
                           error=error, reason=reason, config=config, seed=seed)
    if notes:
        metrics["notes"] = list(notes)
    atomic_write_json(run_dir / "metrics.json", metrics)
    if tensorboard and summary is not None:
        _log_plan(run_dir, task, strategy, model_kind, summary, figure=figure)
    return metrics


def plan_metrics(*, task: Task, strategy: str, options: Mapping, summary: Mapping | None, model: Mapping,
                 error: str | None = None, reason: str | None = None, config: Mapping | None = None,
                 seed: int = 0) -> dict:
    """A plan's metrics.json: ``kind: plan``, ``status`` (ok | failed), ``error`` and ``reason``
    (NoPlanFound's, None when ok), the task, strategy and planner options, the model as used, the
    headline figures (score, n_poses, distance_m, iterations -- of the best partial path on a
    failure, None without one), ``timings`` (search and heuristic seconds), ``plan`` (the full
    summary or None), the resolved config and provenance."""
    stats = dict((summary or {}).get("stats") or {})
    return {
        "schema": PLAN_METRICS_SCHEMA,
        "kind": "plan",
        "status": "failed" if error is not None else "ok",
        "error": error,
        "reason": reason,
        "task": task.to_dict(),
        "strategy": strategy,
        "planner": dict(options),
        "model": dict(model),
        "score": summary["score"] if summary else None,
        "n_poses": summary["n_poses"] if summary else None,
        "distance_m": summary["distance_m"] if summary else None,
        "iterations": stats.get("iterations"),
        "timings": {"search_s": stats.get("time_s"), "heuristic_s": stats.get("heuristic_time_s")},
        "plan": dict(summary) if summary else None,
        "config": dict(config or {}),
        "provenance": provenance(seed),
    }


def _log_plan(run_dir: Path, task: Task, strategy: str, model_kind: str, summary: Mapping, *,
              figure: bool = True) -> None:
    from motionlm.viz.tensorboard import EventWriter, log_png  # no torch: tensorboard's protocol buffers only

    hparams = {"task": str(task.name), "strategy": strategy, "model": model_kind}
    values = {"plan/score": float(summary["score"]), "plan/distance_m": float(summary["distance_m"]),
              "plan/n_poses": float(summary["n_poses"]),
              "plan/iterations": float(summary["stats"].get("iterations", float("nan")))}
    with EventWriter(run_dir / "tb") as writer:
        if figure:
            log_png(writer, f"plan/{task.name or 'task'}", run_dir / "plan.png")
        writer.add_hparams(hparams, values)


def plan_motion_inputs(cfg: Mapping) -> tuple[Scorer, TranslationModel, object | None, dict, dict[str, float]]:
    """:func:`motionlm.pipeline.jobs.plan_inputs` plus the corpus's mean duration per support pose
    (:func:`motionlm.synthesis.support_durations_s`), for ``motion=true``."""
    from motionlm.pipeline.jobs import model_inputs
    from motionlm.planning.translation import fit_translation
    from motionlm.synthesis import support_durations_s

    scorer, corpus, catalogue, used = model_inputs(cfg)
    translation = fit_translation(corpus, cfg.get("translation"),
                                  representatives=catalogue.representatives_ if catalogue is not None else None)
    return scorer, translation, catalogue, used, support_durations_s(corpus)


def write_plan_motion(*, plan_result: Plan, task: Task, translation: TranslationModel, catalogue,
                      durations_s: Mapping[str, float] | None, run_dir: str | Path, fps: float = 100.0,
                      animation: bool = True, pose_events: Sequence[tuple[int, str]] = (),
                      marks_m: Sequence[tuple[float, str]] = (), settings: object | None = None) -> dict:
    """Synthesise ``plan_result``'s whole-body motion (:func:`motionlm.synthesis.synthesise_plan`)
    and write into ``run_dir``: ``motion.trc`` and ``motion.json`` (the corpus export format,
    :mod:`motionlm.motion.export`; the JSON also holds ``plan_tokens``, ``resegmented_tokens``,
    ``token_accuracy``, ``support_exact`` and the physical checks), ``motion.bvh``
    (:func:`~motionlm.motion.export.write_bvh`) and, with ``animation``, ``motion.gif``
    (:func:`motionlm.viz.motion_anim.animate_motion`). Returns the closed loop's summary (what
    the JSON adds, without the contact intervals).

    pose_events: (pose index k, text) shown in the animation from the moment pose k begins (the
    walk app's scene changes); marks_m: (x along the walk, label) drawn as dotted lines. settings: a :class:`motionlm.synthesis.SynthesisSettings` (which
    hand support is a rail or a table, ...)."""
    from motionlm.motion.export import motion_record, write_bvh, write_trc
    from motionlm.synthesis import closed_loop, synthesise_plan

    if catalogue is None:
        raise ConfigError("motion=true needs the shape-pose catalogue of the model's corpus (its representatives); "
                          "this model came without one (an ARPA file alone): give corpus=... too")
    run_dir = Path(run_dir)
    task = task.resolve_neutral(catalogue.representatives_)
    motion = synthesise_plan(plan_result, task, translation=translation, representatives=catalogue.representatives_,
                             durations_s=durations_s, skeletons=catalogue.skeletons_, fps=fps, settings=settings)
    loop = closed_loop(motion, catalogue, plan_result.tokens)
    contacts_s = loop.pop("contacts_s")
    write_trc(motion, run_dir / "motion.trc", motion_id="motion")
    record = motion_record(motion, motion_id="motion", contacts_s=contacts_s)
    summary = {"plan_tokens": list(plan_result.tokens), **loop,
               "ik_clamped_frames": motion.meta["ik_clamped_frames"],
               "held_beyond_reach_frames": motion.meta["held_beyond_reach_frames"]}
    atomic_write_json(run_dir / "motion.json", {**record, **summary})
    write_bvh(motion, run_dir / "motion.bvh")
    if animation:
        from motionlm.viz.motion_anim import animate_motion

        starts = motion.meta["pose_start_s"]
        animate_motion(motion, run_dir / "motion.gif", title=task.name or None, event_show_s=2.5,
                       events=[(float(starts[k]), text) for k, text in pose_events], marks_m=marks_m)
    return summary
