"""The library side of ``experiments/walk.py``: a receding-horizon walk that re-plans as it goes.

The walk is planned from the start (A* or beam), then executed pose by pose. At every pose
transition (``replan_every_pose``) the planner re-plans the rest from the current state
(:class:`~motionlm.planning.replan.PlanState`: the poses executed, the CoM position, the holds in
progress), reusing the scene's admissible bound; when the walk's CoM reaches a
:class:`~motionlm.planning.events.SceneEvent`'s ``at_m`` the task changes (a handrail ends early,
a table appears, the walk grows) and the re-plan runs on the new task, its bound built from the
old scene's where the two agree (``previous=``). What was executed is never changed: every
re-plan continues it (:func:`~motionlm.planning.replan.splice`).

:func:`run_walk` returns a :class:`WalkResult`; :func:`write_walk` writes the run directory:

- ``walk.json``: ``status`` (``ok`` | ``failed``), ``error``/``reason``, the executed ``tokens``
  and ``positions_m``, ``events`` (each with the pose it fired at), ``replans`` (one record per
  re-plan: ``pose``, ``position_m``, ``scene_change``, ``ms`` (the whole re-plan),
  ``bound_ms`` (building or fetching the bound; the cost of a scene change), ``iterations``,
  ``changed`` (whether the rest of the plan differs from the one it replaced), ``status``),
  ``timing`` (medians), the final ``task``, ``valid`` and ``violations`` (the executed walk
  against the task in force at the end);
- ``walk.md``: the executed sequence (Table III layout, the poses where the scene changed
  marked) and the re-planning table;
- with ``motion=true``: the executed walk's synthesised whole-body motion (``motion.trc``,
  ``motion.json``, ``motion.bvh``, ``motion.gif`` with the events written and marked where they
  happened; :func:`motionlm.pipeline.plan.write_plan_motion`);
- ``metrics.json``: ``kind: walk`` and the above without the per-pose lists.
"""

from __future__ import annotations

import statistics
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping, Sequence

from motionlm._io import atomic_write_json, atomic_write_text, provenance
from motionlm.errors import ConfigError, NoPlanFound, TaskError
from motionlm.lm.scoring import Scorer
from motionlm.planning.events import SceneEvent
from motionlm.planning.options import planner_options
from motionlm.planning.plan import Plan
from motionlm.planning.replan import PlanState, replan, replan_bound, splice
from motionlm.planning.search import Problem, astar, beam
from motionlm.planning.task import POSITION_TOL_M, Task
from motionlm.planning.translation import TranslationModel
from motionlm.planning.validate import validate

#: version of walk.json / a walk's metrics.json
WALK_SCHEMA = 1
_BOUND_OPTIONS = ("heuristic", "max_heuristic_states", "cell_m", "context")


@dataclass(frozen=True, kw_only=True)
class WalkResult:
    """A walk as executed: ``executed`` (the whole walk from 0 m, re-plans spliced in; None when
    even the first plan failed), the task in force at the end, the events that fired (``pose``:
    the index of the pose at which each was seen), one record per re-plan, and the status."""

    executed: Plan | None
    task: Task
    events: tuple[Mapping, ...]
    replans: tuple[Mapping, ...]
    status: str = "ok"
    error: str | None = None
    reason: str | None = None
    initial_ms: float = float("nan")
    initial: Plan | None = None
    strategy: str = "astar"
    options: Mapping = field(default_factory=dict)

    def timing(self) -> dict:
        """Medians over the re-plans (ms): all, those without and those with a scene change."""
        ok = [r for r in self.replans if r["status"] == "ok"]

        def med(rows: list, key: str) -> float | None:
            return float(statistics.median(r[key] for r in rows)) if rows else None

        same = med([r for r in ok if not r["scene_change"]], "ms")
        change = [r for r in ok if r["scene_change"]]
        return {"initial_ms": self.initial_ms, "replans": len(self.replans), "replan_ms_median": med(ok, "ms"),
                "replan_ms_max": max((r["ms"] for r in ok), default=None),
                "replans_per_s_median": 1e3 / same if same else None,
                "replan_ms_median_same_scene": same, "scene_change_ms_median": med(change, "ms"),
                "scene_change_bound_ms_median": med(change, "bound_ms")}


def _search(problem: Problem, strategy: str, options: Mapping) -> Plan:
    return astar(problem, **options) if strategy == "astar" else beam(problem, **options)


def run_walk(task: Task, scorer: Scorer, translation: TranslationModel, *, events: Sequence[SceneEvent] = (),
             planner_cfg: Mapping | object | None = None, replan_every_pose: bool = True,
             representatives: Mapping | None = None, skeletons: Mapping | None = None) -> WalkResult:
    """Plan ``task``, execute it pose by pose, apply ``events`` where the CoM reaches them and re-plan
    (at every pose with ``replan_every_pose``, else only at events). planner_cfg: a conf/planner
    option (``astar`` or ``beam``: re-planning needs a search that starts from any state).
    representatives, skeletons: the catalogue's ``representatives_`` and ``skeletons_``, to resolve a
    ``neutral`` start or end pose and for a task's slip limit (``max_slip_m``).

    A re-plan that finds nothing (NoPlanFound), or a scene change the current state cannot live
    with (TaskError: a limb held on a support that is no longer there), ends the walk where it
    stands with ``status: failed`` and the reason; the executed prefix is kept.
    """
    strategy, options = planner_options(planner_cfg if planner_cfg is not None else {"strategy": "astar"})
    if strategy not in ("astar", "beam"):
        raise ConfigError(f"walk: planner.strategy must be astar or beam (a re-plan starts from any state), got {strategy!r}")
    if representatives is not None:
        task = task.resolve_neutral(representatives)
    pending = sorted(events, key=lambda e: e.at_m)
    geometry = {"representatives": representatives, "skeletons": skeletons}
    problem = Problem(task, scorer, translation, **geometry)
    t0 = time.perf_counter()
    try:
        executed = _search(problem, strategy, options)
    except NoPlanFound as exc:
        return WalkResult(executed=None, task=task, events=(), replans=(), status="failed", error=str(exc),
                          reason=exc.reason, strategy=strategy, options=options)
    initial_ms = (time.perf_counter() - t0) * 1e3
    initial = executed
    fired: list[dict] = []
    records: list[dict] = []
    status, error, reason = "ok", None, None
    bound_kw = {k: options[k] for k in _BOUND_OPTIONS if k in options}
    k = 0
    while k < len(executed.tokens) - 1:
        k += 1  # the robot now stands in pose k
        x = executed.positions_m()[k]
        seen = [e for e in pending if e.at_m <= x + POSITION_TOL_M]
        if not seen and (not replan_every_pose or k == len(executed.tokens) - 1):
            continue
        new_task = task
        try:
            for e in seen:
                new_task = e.apply(new_task)
        except TaskError as exc:
            status, error, reason = "failed", str(exc), "event"
            break
        for e in seen:
            pending.remove(e)
            fired.append({"pose": k, "position_m": x, "at_m": e.at_m, "kind": e.kind, "text": e.describe()})
        change = bool(seen)
        new_problem = Problem(new_task, scorer, translation, **geometry) if change else problem
        state = PlanState.from_plan_prefix(executed, k, problem=new_problem)
        t1 = time.perf_counter()
        try:
            replan_bound(new_problem, state, previous=problem if change else None, **bound_kw)
            t2 = time.perf_counter()
            rest = replan(state, new_problem, strategy=strategy, previous=problem if change else None, **options)
        except (NoPlanFound, TaskError) as exc:
            ms = (time.perf_counter() - t1) * 1e3
            status, error = "failed", str(exc)
            reason = exc.reason if isinstance(exc, NoPlanFound) else "state"
            records.append({"pose": k, "position_m": x, "scene_change": change, "ms": ms, "bound_ms": None,
                            "iterations": None, "changed": None, "status": "failed", "reason": reason})
            task = new_task
            break
        t3 = time.perf_counter()
        changed = rest.tokens != executed.tokens[k:]
        records.append({"pose": k, "position_m": x, "scene_change": change, "ms": (t3 - t1) * 1e3,
                        "bound_ms": (t2 - t1) * 1e3, "iterations": rest.stats.iterations, "changed": changed,
                        "status": "ok", "reason": None})
        executed = splice(executed, k, rest)
        task, problem = new_task, new_problem
    return WalkResult(executed=executed, task=task, events=tuple(fired), replans=tuple(records), status=status,
                      error=error, reason=reason, initial_ms=initial_ms, initial=initial, strategy=strategy,
                      options=options)


def walk_markdown(result: WalkResult) -> str:
    """walk.md: the executed sequence (a row per transition, ``event`` where the scene changed)
    and the re-planning table."""
    lines = [f"# walk: {result.task.name or 'task'} ({result.strategy}, status {result.status})", ""]
    if result.error:
        lines += [f"**failed** ({result.reason}): {result.error}", ""]
    at_pose = {}
    for e in result.events:
        at_pose.setdefault(e["pose"], []).append(e["text"])
    if result.executed is not None:
        ex = result.executed
        lines += ["| | Origin Pose | Destination P. | Transl. | Dist. | LM Prob. | Pen. | scene |",
                  "|---:|---|---|---:|---:|---:|---:|---|"]
        for s in ex.steps:
            lines.append(f"| {s.index} | {s.origin} | {s.destination} | {s.translation_m:.2f}m | {s.distance_m:.2f}m | "
                         f"{s.prob:.2f} | {(-s.penalty or 0):g} | {'; '.join(at_pose.get(s.index, []))} |")
        lines += ["", f"score {ex.score:.3f}; {len(ex.tokens)} poses, {ex.distance_m:.2f} m", ""]
    t = result.timing()
    lines += ["## Re-planning", "",
              f"first plan {t['initial_ms']:.1f} ms; {t['replans']} re-plans, median {_ms(t['replan_ms_median'])} "
              f"(same scene {_ms(t['replan_ms_median_same_scene'])}, scene change {_ms(t['scene_change_ms_median'])}, "
              f"of it the bound {_ms(t['scene_change_bound_ms_median'])})", "",
              "| pose | at | scene change | re-plan | bound | iterations | plan changed |", "|---:|---:|---|---:|---:|---:|---|"]
    for r in result.replans:
        lines.append(f"| {r['pose']} | {r['position_m']:.2f} m | {'yes' if r['scene_change'] else ''} | {r['ms']:.1f} ms | "
                     f"{_ms(r['bound_ms'])} | {r['iterations'] if r['iterations'] is not None else '–'} | "
                     f"{'yes' if r['changed'] else ('failed' if r['status'] != 'ok' else '')} |")
    return "\n".join(lines) + "\n"


def _ms(v: float | None) -> str:
    return "–" if v is None else f"{v:.1f} ms"


def write_walk(result: WalkResult, run_dir: str | Path, *, scorer: Scorer, translation: TranslationModel,
               catalogue=None, durations_s: Mapping[str, float] | None = None, motion: bool = True,
               animation: bool = True, events: Sequence[SceneEvent] = (), config: Mapping | None = None,
               seed: int = 0, model: Mapping | None = None, notes: Sequence[str] = ()) -> dict:
    """Write walk.json, walk.md, the motion files (``motion``) and metrics.json into ``run_dir``
    (see the module docstring); return the metrics."""
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    ex = result.executed
    geometry = {"representatives": catalogue.representatives_, "skeletons": catalogue.skeletons_} if catalogue is not None else {}
    violations = (validate(ex, result.task, translation=translation, scorer=scorer, **geometry)
                  if ex is not None and ex.complete else [])
    record = {
        "kind": "walk", "schema": WALK_SCHEMA, "status": result.status, "error": result.error, "reason": result.reason,
        "task": result.task.to_dict(), "strategy": result.strategy, "planner": dict(result.options),
        "tokens": list(ex.tokens) if ex is not None else None,
        "positions_m": list(ex.positions_m()) if ex is not None else None,
        "initial_tokens": list(result.initial.tokens) if result.initial is not None else None,
        "score": ex.score if ex is not None else None, "distance_m": ex.distance_m if ex is not None else None,
        "valid": ex is not None and not violations, "violations": violations,
        "events": list(result.events), "replans": list(result.replans), "timing": result.timing(),
        "notes": list(notes),
    }
    if ex is not None:
        ex.save_json(run_dir / "plan.json")
    atomic_write_json(run_dir / "walk.json", record)
    atomic_write_text(run_dir / "walk.md", walk_markdown(result))
    metrics = {k: v for k, v in record.items() if k not in ("tokens", "positions_m", "initial_tokens", "replans")}
    metrics.update({"n_poses": len(ex.tokens) if ex is not None else None, "model": dict(model or {}),
                    "config": dict(config) if config is not None else None, "provenance": provenance(seed)})
    if motion and ex is not None and result.status == "ok":
        from motionlm.pipeline.plan import write_plan_motion
        from motionlm.synthesis import SynthesisSettings

        kinds = {"LH": "handrail", "RH": "handrail"}
        for e in events:
            if e.kind == "window_added" and e.limb in kinds:
                kinds[str(e.limb)] = e.surface
        metrics["motion"] = write_plan_motion(
            plan_result=ex, task=result.task, translation=translation, catalogue=catalogue, durations_s=durations_s,
            run_dir=run_dir, animation=animation, settings=SynthesisSettings(support_kinds=kinds),
            pose_events=[(e["pose"], f"event {i + 1} at {e['position_m']:.2f} m: {e['text']}; re-planned")
                         for i, e in enumerate(result.events)],
            marks_m=[(e["position_m"], f"event {i + 1}") for i, e in enumerate(result.events)])
    atomic_write_json(run_dir / "metrics.json", metrics)
    return metrics


__all__ = ["WALK_SCHEMA", "WalkResult", "run_walk", "walk_markdown", "write_walk"]
