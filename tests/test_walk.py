"""The receding-horizon walk (issue 13 section 2, experiments/walk.py): scene events change the
task; the walk is executed pose by pose and re-planned from the current state; what was executed
never changes; the executed walk validates against the task in force at the end. Hand-made
corpus and count-based Scorers (tests/test_planning_fixtures.py); the app end to end on the
default corpus (slow)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from motionlm.errors import ConfigError, TaskError
from motionlm.pipeline.walk import run_walk, walk_markdown, write_walk
from motionlm.planning import ContactWindow, Problem, astar, paper_task, validate
from motionlm.planning.events import SceneEvent
from test_planning_properties import MODELS, TM

ROOT = Path(__file__).resolve().parents[1]


def test_events_change_the_task_as_they_say():
    t = paper_task(2)  # RH 1-3 m, LH 4-6 m
    early = SceneEvent(at_m=1.5, kind="window_ends", limb="RH", early_m=0.5).apply(t)
    assert [(w.limb, w.start_m, w.end_m) for w in early.windows] == [("LH", 4.0, 6.0), ("RH", 1.0, 2.5)]
    gone = SceneEvent(at_m=0.5, kind="window_ends", limb="RH", early_m=5.0).apply(t)
    assert [w.limb for w in gone.windows] == ["LH"]
    added = SceneEvent(at_m=2.0, kind="window_added", limb="LH", start_m=6.5, end_m=7.5, surface="table").apply(t)
    assert ContactWindow("LH", 6.5, 7.5) in added.windows and len(added.windows) == 3
    assert SceneEvent(at_m=1.0, kind="walk_extended", extra_m=2.0).apply(t).distance_m == 10.0
    assert "0.5 m early" in SceneEvent(at_m=1.5, kind="window_ends", limb="RH", early_m=0.5).describe()


@pytest.mark.parametrize("bad, match", [
    (dict(at_m=1.0, kind="window_ends", limb="RH"), "early_m"),
    (dict(at_m=1.0, kind="teleport"), "kind"),
    (dict(at_m=-1.0, kind="walk_extended", extra_m=1.0), "at_m"),
    (dict(at_m=1.0, kind="window_added", limb="LH", start_m=2.0), "start_m and end_m"),
    (dict(at_m=1.0, kind="window_added", limb="LH", start_m=3.0, end_m=2.0), "end_m"),
    (dict(at_m=1.0, kind="window_added", limb="LF", start_m=1.0, end_m=2.0, surface="table"), "foot"),
    (dict(at_m=1.0, kind="window_added", limb="LH", start_m=1.0, end_m=2.0, surface="sofa"), "surface"),
])
def test_bad_events_are_refused_with_the_field(bad, match):
    with pytest.raises(TaskError, match=match):
        SceneEvent(**bad)


def test_an_event_that_does_not_apply_says_why():
    with pytest.raises(TaskError, match="no LH window"):
        SceneEvent(at_m=1.0, kind="window_ends", limb="LH", early_m=0.5).apply(paper_task(1))


@pytest.mark.parametrize("every", [True, False])
def test_without_events_the_walk_is_the_plan_from_the_start(every):
    lm = MODELS["trigram"]
    r = run_walk(paper_task(1), lm, TM, replan_every_pose=every)
    full = astar(Problem(paper_task(1), lm, TM))
    assert r.status == "ok" and r.executed.tokens == full.tokens  # A* exact: the rest of the optimum each time
    assert len(r.replans) == (len(full.tokens) - 2 if every else 0)
    assert not any(rec["changed"] for rec in r.replans) and not any(rec["scene_change"] for rec in r.replans)


def test_a_scene_change_replans_from_where_the_robot_stands_and_keeps_the_executed_prefix():
    lm = MODELS["trigram"]
    task = paper_task(2)
    ev = (SceneEvent(at_m=0.8, kind="window_ends", limb="RH", early_m=0.8),
          SceneEvent(at_m=2.0, kind="window_added", limb="RH", start_m=6.5, end_m=7.5))
    r = run_walk(task, lm, TM, events=ev)
    assert r.status == "ok", r.error
    assert [e["kind"] for e in r.events] == ["window_ends", "window_added"]
    final = ev[1].apply(ev[0].apply(task))
    assert r.task.windows == final.windows
    assert validate(r.executed, final, translation=TM, scorer=lm) == []
    # what was executed before each change is the walk's prefix: the plan in force then, up to the pose
    first = r.events[0]["pose"]
    assert r.executed.tokens[:first + 1] == r.initial.tokens[:first + 1]
    changes = [rec for rec in r.replans if rec["scene_change"]]
    assert len(changes) == 2 and all(rec["bound_ms"] is not None for rec in changes)
    md = walk_markdown(r)
    assert "RH support ends 0.8 m early" in md and "## Re-planning" in md
    t = r.timing()
    assert t["replans"] == len(r.replans) and t["scene_change_ms_median"] is not None


def test_a_change_the_current_state_cannot_live_with_ends_the_walk_with_the_reason(tmp_path):
    lm = MODELS["trigram"]
    task = paper_task(1)
    full = astar(Problem(task, lm, TM))
    k = next(i for i, tok in enumerate(full.tokens) if "RH" in tok)  # the first pose holding the rail
    x = full.positions_m()[k]
    # the rail vanishes under the hand: seen at that pose, it ends before the robot stands
    ev = (SceneEvent(at_m=x, kind="window_ends", limb="RH", early_m=3.0 - x + 0.01),)  # now [1, x - 0.01]
    r = run_walk(task, lm, TM, events=ev)
    assert r.status == "failed" and r.reason == "state" and "constraint 2" in r.error
    assert r.executed is not None and r.executed.tokens[:k + 1] == full.tokens[:k + 1]
    m = write_walk(r, tmp_path, scorer=lm, translation=TM, motion=False)
    assert m["status"] == "failed" and m["error"]
    assert json.loads((tmp_path / "walk.json").read_text())["replans"][-1]["status"] == "failed"


def test_best_first_cannot_replan():
    with pytest.raises(ConfigError, match="astar or beam"):
        run_walk(paper_task(1), MODELS["trigram"], TM, planner_cfg={"strategy": "best_first"})


def test_the_walk_writes_its_records(tmp_path):
    lm = MODELS["trigram"]
    r = run_walk(paper_task(1), lm, TM, events=(SceneEvent(at_m=2.0, kind="walk_extended", extra_m=1.0),))
    m = write_walk(r, tmp_path, scorer=lm, translation=TM, motion=False)
    assert m["kind"] == "walk" and m["status"] == "ok" and m["valid"] and m["task"]["distance_m"] == 7.0
    w = json.loads((tmp_path / "walk.json").read_text())
    assert len(w["tokens"]) == len(w["positions_m"]) and w["positions_m"][-1] >= 7.0
    assert w["events"][0]["kind"] == "walk_extended" and (tmp_path / "walk.md").exists() and (tmp_path / "plan.json").exists()


@pytest.mark.slow
def test_the_walk_app_replans_and_writes_the_motion_with_the_events(tmp_path):
    # the animation (tens of seconds of drawing) is left out here: animate_motion with events and
    # marks is tested in test_synthesis.py, the app's GIF by the README's default run
    out = subprocess.run([sys.executable, "experiments/walk.py", "animation=false", f"hydra.run.dir={tmp_path}"],
                         cwd=ROOT, capture_output=True, text=True, timeout=900)
    assert out.returncode == 0, out.stderr[-2000:]
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert m["status"] == "ok" and m["valid"] and [e["kind"] for e in m["events"]] == ["window_ends", "window_added"]
    assert m["timing"]["replans"] >= 10 and m["timing"]["scene_change_ms_median"] is not None
    assert m["motion"]["support_exact"] and m["motion"]["token_accuracy"] >= 0.95
    for name in ("walk.md", "walk.json", "plan.json", "motion.trc", "motion.json", "motion.bvh", "config.yaml"):
        assert (tmp_path / name).exists(), name
    assert not (tmp_path / "motion.gif").exists()
    assert m["task"]["max_slip_m"] == 0.25 and m["notes"] and "max_slip_m" in out.stdout
    assert "the handrail ends 0.5 m early" in (tmp_path / "walk.md").read_text()


def test_a_walk_under_a_slip_limit_keeps_every_hold_in_place():
    """A task's slip limit (max_slip_m; motion=true sets 0.25 m) holds across re-plans and scene
    changes: the state carries each held limb's contact interval, the executed walk validates."""
    import dataclasses

    from test_planning_slip import REPS

    lm = MODELS["trigram"]
    task = dataclasses.replace(paper_task(1), max_slip_m=0.5)
    ev = (SceneEvent(at_m=1.5, kind="window_ends", limb="RH", early_m=0.5),)
    r = run_walk(task, lm, TM, events=ev, representatives=REPS)
    assert r.status == "ok", r.error
    assert validate(r.executed, r.task, translation=TM, scorer=lm, representatives=REPS) == []
    with pytest.raises(ConfigError, match="representatives"):
        run_walk(task, lm, TM)
