"""Issue 13 part 1: plan -> whole-body motion (motionlm.synthesis), the closed loop back to tokens,
the BVH export, the animation and the plan app's ``motion=true``."""

from __future__ import annotations

import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from motionlm.errors import ConfigError, NoPlanFound
from motionlm.motion.export import ExportError, write_bvh, write_trc
from motionlm.motion.readers import read_motion
from motionlm.motion.readers.bvh import read_bvh
from motionlm.motion.record import Motion, Skeleton
from motionlm.motion.synthetic import SKELETON_NAMES, SyntheticConfig, generate_trial, trial_plan, trial_rngs
from motionlm.pipeline.plan import MOTION_MAX_SLIP_M, motion_task
from motionlm.planning import ContactWindow, Task, TranslationModel, paper_task, plan, validate
from motionlm.synthesis import (
    DEFAULT_DURATIONS_S,
    closed_loop,
    edit_distance,
    motion_checks,
    resegment,
    support_durations_s,
    support_sequence,
    synthesise_plan,
    token_accuracy,
)
from motionlm.synthesis.layout import pchip, timeline

ROOT = Path(__file__).resolve().parents[1]
BVH_MAPPING = {"pelvis": "pelvis", "LF": "ankle_L", "RF": "ankle_R", "LH": "hand_L", "RH": "hand_R",
               "hip_L": "hip_L", "hip_R": "hip_R"}


@pytest.fixture(scope="module")
def setup():
    """The default corpus, its catalogue, the 5-gram WB model, the translation model and durations."""
    from conftest import compose_app

    from motionlm.lm.factory import fit_scorer
    from conftest import default_corpus

    corpus, catalogue = default_corpus(0)
    lm = fit_scorer(compose_app("plan")["model"], corpus.token_lists())
    return {"corpus": corpus, "catalogue": catalogue, "lm": lm, "tm": TranslationModel().fit(corpus),
            "durations": support_durations_s(corpus)}


def _synthesise(setup, task, p, **kw):
    cat = setup["catalogue"]
    return synthesise_plan(p, task, translation=setup["tm"], representatives=cat.representatives_,
                           durations_s=setup["durations"], skeletons=cat.skeletons_, **kw)


def _plan(setup, task):
    """The A* plan of ``task`` as ``motion=true`` plans it (the slip limit set where the task has none)."""
    cat = setup["catalogue"]
    return plan(motion_task(task)[0], setup["lm"], setup["tm"], strategy="astar", representatives=cat.representatives_,
                skeletons=cat.skeletons_)


@pytest.fixture(scope="module")
def paper(setup):
    out = {}
    for n in (1, 2, 3):
        task = paper_task(n, setup["catalogue"].representatives_)
        p = _plan(setup, task)
        out[n] = (task, p, _synthesise(setup, task, p))
    return out


# ---- small parts -----------------------------------------------------------------------------


def test_token_accuracy_is_one_minus_normalised_edit_distance():
    assert edit_distance(["a", "b", "c"], ["a", "c"]) == 1
    assert edit_distance(["a", "b"], ["b", "a"]) == 2
    assert token_accuracy(["a", "b", "c", "d"], ["a", "x", "c", "d"]) == pytest.approx(0.75)
    assert token_accuracy(["a", "b", "c", "d"], ["a", "b", "c", "d", "e"]) == pytest.approx(0.75)
    assert token_accuracy(["a"], ["b", "c", "d"]) == 0.0
    assert support_sequence(["LFRF_3", "LFRH_12"]) == ["LFRF", "LFRH"]
    with pytest.raises(ConfigError):
        token_accuracy([], ["a"])


def test_pchip_passes_through_the_knots_without_overshoot():
    x = np.array([0.0, 1.0, 1.5, 3.0])
    y = np.array([0.0, 1.0, 1.0, 2.0])
    t = np.linspace(-1.0, 4.0, 501)
    v = pchip(x, y, t)
    assert np.allclose(pchip(x, y, x), y)
    assert np.all(np.diff(v) >= -1e-12)  # monotone data, monotone curve
    assert np.all((v >= 0) & (v <= 2))
    assert np.allclose(v[t > 1.0][t[t > 1.0] < 1.5], 1.0)  # flat between equal knots (a hold)


def test_timeline_needs_a_duration_for_every_support_pose():
    line = timeline(["LFRF_1", "LF_2", "LFRF_3"], {"LFRF": 0.2, "LF": 0.4}, start_time_s=1.0, stand_s=0.5)
    assert np.allclose(line.start_s, [1.0, 1.5, 1.9]) and np.allclose(line.end_s, [1.5, 1.9, 2.4])
    assert [(h.limb, h.first, h.last) for h in line.holds()] == [("LF", 0, 2), ("RF", 0, 0), ("RF", 2, 2)]
    with pytest.raises(ConfigError, match="RFRH"):
        timeline(["LFRF_1", "RFRH_2"], {"LFRF": 0.2})


def test_support_durations_leave_out_the_standing_ends(setup):
    d = setup["durations"]
    assert set(d) >= {"LF", "RF", "LFRF", "LFRFRH", "RFRH"}
    assert 0.1 < d["LFRF"] < 0.3 < d["LF"] < 0.6  # double support is short once standing is left out
    assert DEFAULT_DURATIONS_S.keys() == d.keys()
    assert all(abs(DEFAULT_DURATIONS_S[k] - v) <= 0.005 for k, v in d.items())  # the documented defaults are these


# ---- the closed loop ---------------------------------------------------------------------------


def test_the_slip_limit_is_what_task_3_needed(setup, paper):
    """Paper tasks 1 and 2 keep their optimum under motion=true's slip limit; task 3's free optimum
    breaks it (validate names the hand), and its plan under the limit is valid."""
    cat = setup["catalogue"]
    for n in (1, 2, 3):
        task, p, _ = paper[n]
        free = plan(task, setup["lm"], setup["tm"], strategy="astar")
        errs = validate(free, motion_task(task)[0], translation=setup["tm"], scorer=setup["lm"],
                        representatives=cat.representatives_, skeletons=cat.skeletons_)
        assert validate(p, motion_task(task)[0], translation=setup["tm"], scorer=setup["lm"],
                        representatives=cat.representatives_, skeletons=cat.skeletons_) == []
        if n == 3:
            assert any(e.startswith("RH holds one contact") for e in errs) and p.score < free.score
        else:
            assert errs == [] and p.tokens == free.tokens


@pytest.mark.parametrize("n", [1, 2, 3])
def test_closed_loop_on_the_paper_tasks(setup, paper, n):
    task, p, motion = paper[n]
    got = resegment(motion, setup["catalogue"])
    assert support_sequence(got) == support_sequence(p.tokens)
    # planned with the slip limit (motion=true's): without it paper task 3's plan holds the right
    # hand from LFLHRH_2 to LFRFRH_5 while its poses put that hand 0.58 m apart, no fixed hold
    # satisfies them all and it read back at 0.875 (docs/planning.md, "Plans the body can execute")
    assert token_accuracy(p.tokens, got) >= 0.95
    checks = motion_checks(motion)
    assert checks["contact_drift_m"] <= 0.01
    assert checks["bone_length_range_m"] <= 1e-6
    assert checks["reach_excess_m"] <= 1e-6
    assert motion.meta["held_beyond_reach_frames"] == {"LH": 0, "RH": 0}
    # the CoM passes through the planned positions
    assert np.max(np.abs(motion.meta["com_error_at_poses_m"])) < 0.05
    assert motion.meta["plan_tokens"] == list(p.tokens)


def test_motion_is_a_reader_like_record_with_the_task_scene(paper):
    task, p, motion = paper[2]
    assert isinstance(motion, Motion) and motion.skeleton.names == SKELETON_NAMES
    kinds = sorted(s.kind for s in motion.surfaces)
    assert kinds == ["floor", "handrail", "handrail"]  # task 2: a rail for each hand window
    assert abs(motion.frame_rate_hz - 100.0) < 1e-6
    assert set(motion.contacts_truth) == {"LF", "RF", "LH", "RH"}
    rail = next(s for s in motion.surfaces if s.name == "handrail_right")
    assert rail.p0_m[0] <= 1.0 and rail.p1_m[0] >= 3.0 and rail.p0_m[1] < 0  # spans the RH window, on the right
    # a held hand is on its rail
    held = motion.contacts_truth["RH"]
    assert held.any()
    assert np.max(np.abs(rail.distance_m(motion.points_world_m["RH"][held]))) < 0.02


def test_a_continuation_starts_where_it_is_told(setup, paper):
    task, p, motion = paper[1]
    later = _synthesise(setup, task, p, start_time_s=3.0, start_position_m=2.5)
    assert later.times_s[0] == pytest.approx(3.0)
    assert np.allclose(later.points_world_m["pelvis"][:, 0] - 2.5, motion.points_world_m["pelvis"][:, 0], atol=1e-9)
    assert resegment(later, setup["catalogue"]) == resegment(motion, setup["catalogue"])


def test_a_given_scene_is_held_on(setup, paper):
    task, p, motion = paper[1]
    rail = next(s for s in motion.surfaces if s.kind == "handrail")
    from motionlm.motion.record import Surface

    higher = Surface(**{**rail.to_dict(), "p0_m": (0.5, rail.p0_m[1], rail.p0_m[2] + 0.05),
                        "p1_m": (4.0, rail.p1_m[1], rail.p1_m[2] + 0.05)})
    m = _synthesise(setup, task, p, scene=[higher])
    held = m.contacts_truth["RH"]
    assert np.max(np.abs(higher.distance_m(m.points_world_m["RH"][held]))) < 0.02
    assert support_sequence(resegment(m, setup["catalogue"])) == support_sequence(p.tokens)
    with pytest.raises(ConfigError, match="no handrail or table on the right"):
        _synthesise(setup, task, p, scene=[Surface(**{**rail.to_dict(), "p0_m": (0.5, 0.4, 0.9), "p1_m": (4.0, 0.4, 0.9)})])


def test_synthesis_names_what_it_lacks(setup, paper):
    task, p, _ = paper[1]
    reps = dict(setup["catalogue"].representatives_)
    del reps[p.tokens[3]]
    with pytest.raises(ConfigError, match=p.tokens[3]):
        synthesise_plan(p, task, translation=setup["tm"], representatives=reps)
    with pytest.raises(ConfigError, match="no RH window"):
        synthesise_plan(p, Task(distance_m=6.0, name="no_windows"), translation=setup["tm"],
                        representatives=setup["catalogue"].representatives_)


def _random_task(dist: float, hands: dict[str, tuple[float, float]]) -> Task:
    """Hand windows ``limb -> (start, length)``, the default hand holds (1.5 m): with the slip
    limit bounding what a hold's poses disagree on, no shorter hold is needed."""
    wins = tuple(ContactWindow(limb, a, min(dist, a + length)) for limb, (a, length) in hands.items())
    return Task(distance_m=dist, windows=wins, start_token="neutral", end_token="neutral", name="random")


@st.composite
def random_tasks(draw):
    dist = draw(st.floats(2.0, 7.0))
    hands = {limb: (draw(st.floats(0.3, max(0.4, dist - 1.5))), draw(st.floats(0.8, 2.5)))
             for limb in ("LH", "RH") if draw(st.booleans())}
    return _random_task(dist, hands)


def _loop_of(setup, task):
    """The closed loop of the task's A* plan, or None for an infeasible task."""
    task = task.resolve_neutral(setup["catalogue"].representatives_)
    try:
        p = _plan(setup, task)
    except NoPlanFound:
        return None
    return p, closed_loop(_synthesise(setup, task, p), setup["catalogue"], p.tokens)


@pytest.mark.slow
@settings(max_examples=25, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(task=random_tasks())
def test_closed_loop_invariants_on_random_tasks(setup, task):
    out = _loop_of(setup, task)
    if out is None:
        return  # infeasible task
    p, loop = out
    assert loop["support_exact"], (p.tokens, loop["resegmented_tokens"])
    # a short plan holding both hands loses a pose or two (0.83 on a 12-pose plan): the pooled
    # figure below is the acceptance bar
    assert loop["token_accuracy"] >= 0.8, (p.tokens, loop["resegmented_tokens"])
    assert loop["contact_drift_m"] <= 0.01 and loop["bone_length_range_m"] <= 1e-6 and loop["reach_excess_m"] <= 1e-6


@pytest.mark.slow
def test_token_accuracy_on_50_random_feasible_tasks(setup):
    """Pooled over 50 feasible random tasks (seeded; infeasible ones skipped): total edit distance
    over total planned poses (1.000 with the slip limit of motion=true, 0.951 and two support-pose
    sequences wrong without it), every support-pose sequence exact."""
    rng = np.random.default_rng(2)
    errors = poses = planned = 0
    while planned < 50:
        dist = float(rng.uniform(2.0, 7.0))
        hands = {limb: (float(rng.uniform(0.3, max(0.4, dist - 1.5))), float(rng.uniform(0.8, 2.5)))
                 for limb in ("LH", "RH") if rng.random() < 0.6}
        out = _loop_of(setup, _random_task(dist, hands))
        if out is None:
            continue
        p, loop = out
        planned += 1
        assert loop["support_exact"], (p.tokens, loop["resegmented_tokens"])
        assert loop["contact_drift_m"] <= 0.01
        errors += edit_distance(p.tokens, loop["resegmented_tokens"])
        poses += len(p.tokens)
    assert 1.0 - errors / poses >= 0.95


# ---- files ---------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def walk():
    """One trial of the synthetic generator (a skeleton of fixed lengths, 100 Hz)."""
    cfg = SyntheticConfig(trials_per_task=1)
    spec = trial_plan(cfg)[2]
    draws, noise = trial_rngs(0, spec)
    return generate_trial(cfg, spec, rng=draws, noise_rng=noise, seed=0)


def _bvh_lib_fk(path: Path) -> dict[str, np.ndarray]:
    """Joint positions (T, 3) per joint from the third-party ``bvh`` parser's offsets and channels
    (its own reading of the file; the forward kinematics written out here from the BVH definition)."""
    bvh = pytest.importorskip("bvh")
    doc = bvh.Bvh(path.read_text())
    names = doc.get_joints_names()
    T = doc.nframes

    def rot(axis: str, deg: np.ndarray) -> np.ndarray:
        a = np.radians(deg)
        c, s = np.cos(a), np.sin(a)
        R = np.zeros((len(a), 3, 3))
        i = "XYZ".index(axis)
        j, k = (i + 1) % 3, (i + 2) % 3
        R[:, i, i] = 1.0
        R[:, j, j], R[:, j, k], R[:, k, j], R[:, k, k] = c, -s, s, c
        return R

    pose, pos = {}, {}
    for name in names:
        chans = doc.joint_channels(name)
        values = np.array([doc.frame_joint_channels(f, name, chans) for f in range(T)], dtype=float).reshape(T, len(chans))
        R = np.broadcast_to(np.eye(3), (T, 3, 3)).copy()
        for k, ch in enumerate(chans):
            if ch.endswith("rotation"):
                R = R @ rot(ch[0], values[:, k])
        parent = doc.joint_parent(name)
        if parent is None:
            p = values[:, [chans.index(f"{a}position") for a in "XYZ"]]
            Rw = R
        else:
            p = pos[parent.name] + np.einsum("tij,j->ti", pose[parent.name], np.array(doc.joint_offset(name)))
            Rw = pose[parent.name] @ R
        pos[name], pose[name] = p, Rw
    return pos


def test_bvh_reads_back_with_our_reader_and_a_third_party_parser(walk, tmp_path):
    path = write_bvh(walk, tmp_path / "walk.bvh")
    back = read_bvh(path, mapping=BVH_MAPPING)
    assert back.meta["units"] == "cm" and back.n_frames == walk.n_frames
    for j, name in enumerate(SKELETON_NAMES):
        assert np.max(np.abs(back.points_world_m[f"joint/{name}"] - walk.skeleton.p_world_m[:, j])) < 1e-6, name
    fk = _bvh_lib_fk(path)
    for j, name in enumerate(SKELETON_NAMES):  # file: y up, centimetres
        p = fk[name] / 100.0
        world = np.stack([p[:, 0], -p[:, 2], p[:, 1]], axis=1)
        assert np.max(np.abs(world - walk.skeleton.p_world_m[:, j])) < 1e-6, name


def test_bvh_refuses_a_skeleton_whose_bones_stretch(walk, tmp_path):
    p = np.array(walk.skeleton.p_world_m)
    p[10:, SKELETON_NAMES.index("knee_L")] += [0.0, 0.0, 0.01]
    stretched = Motion(times_s=walk.times_s, points_world_m=walk.points_world_m, com_world_m=walk.com_world_m,
                       R_world_body=walk.R_world_body, skeleton=Skeleton(names=SKELETON_NAMES, parents=walk.skeleton.parents,
                                                                         p_world_m=p))
    with pytest.raises(ExportError, match="hip_L -> knee_L changes length"):
        write_bvh(stretched, tmp_path / "bad.bvh")
    with pytest.raises(ConfigError, match="units"):
        write_bvh(walk, tmp_path / "x.bvh", units="inch")


def test_synthesised_motion_trc_and_bvh_read_back(paper, tmp_path):
    _, _, motion = paper[1]
    back = read_motion(write_trc(motion, tmp_path / "m.trc"))
    for limb in ("LF", "RF", "LH", "RH", "pelvis"):
        assert np.max(np.abs(back.points_world_m[limb] - motion.points_world_m[limb])) < 1e-6
    bvh_back = read_bvh(write_bvh(motion, tmp_path / "m.bvh"), mapping=BVH_MAPPING)
    assert np.max(np.abs(bvh_back.points_world_m["joint/hand_R"] - motion.skeleton.p_world_m[:, -1])) < 1e-6


def test_animation_writes_a_small_gif(paper, tmp_path):
    from PIL import Image

    from motionlm.viz.motion_anim import animate_motion

    _, _, motion = paper[1]
    keep = slice(150, 260)  # about a second around the first grasp
    part = Motion(times_s=motion.times_s[keep], points_world_m={k: v[keep] for k, v in motion.points_world_m.items()},
                  com_world_m=motion.com_world_m[keep], R_world_body=motion.R_world_body[keep], surfaces=motion.surfaces,
                  skeleton=Skeleton(names=motion.skeleton.names, parents=motion.skeleton.parents,
                                    p_world_m=motion.skeleton.p_world_m[keep]),
                  contacts_truth={k: v[keep] for k, v in motion.contacts_truth.items()}, meta=motion.meta)
    path = animate_motion(part, tmp_path / "m.gif", fps=4, events=[(2.0, "table appears")],
                          marks_m=[(float(part.points_world_m["pelvis"][0, 0]), "event 1")])  # the walk app's marks
    with Image.open(path) as im:
        assert im.size[0] == 640 and im.n_frames >= 4
        colours = []
        for k in (0, im.n_frames - 1):
            im.seek(k)
            rgb = np.asarray(im.convert("RGB")).reshape(-1, 3).astype(int)
            colours.append({name: bool(np.any(np.abs(rgb - ref).sum(axis=1) <= 12))
                            for name, ref in (("red", (255, 0, 0)), ("blue", (31, 119, 180)))})
    # the one palette keeps the contact red from the start and the event's blue, written later
    assert colours[0]["red"] and colours[1]["red"] and colours[1]["blue"]
    with pytest.raises(ConfigError, match="gif"):
        animate_motion(part, tmp_path / "m.png")
    if shutil.which("ffmpeg") is None:
        with pytest.raises(ConfigError, match="ffmpeg"):
            animate_motion(part, tmp_path / "m.mp4")
        assert not (tmp_path / "m.mp4").exists()


@pytest.mark.slow
def test_plan_app_writes_the_motion(tmp_path):
    run_dir = tmp_path / "run"
    proc = subprocess.run([sys.executable, str(ROOT / "experiments" / "plan.py"), "task=paper_task1", "motion=true",
                           "tensorboard=false", f"hydra.run.dir={run_dir}"], cwd=ROOT, capture_output=True, text=True,
                          timeout=900)
    assert proc.returncode == 0, proc.stderr[-2000:]
    rec = json.loads((run_dir / "motion.json").read_text())
    assert rec["plan_tokens"] == json.loads((run_dir / "plan.json").read_text())["tokens"]
    assert rec["support_exact"] and rec["token_accuracy"] >= 0.95
    metrics = json.loads((run_dir / "metrics.json").read_text())
    assert metrics["task"]["max_slip_m"] == MOTION_MAX_SLIP_M and "max_slip_m" in metrics["notes"][0]
    assert "max_slip_m" in proc.stdout
    assert len(rec["resegmented_tokens"]) == len(rec["plan_tokens"])
    assert set(rec["contacts"]) == {"LF", "RF", "LH", "RH"} and rec["units"] == "m"
    assert read_motion(run_dir / "motion.trc").n_frames == read_bvh(run_dir / "motion.bvh", mapping=BVH_MAPPING).n_frames
    assert 0 < (run_dir / "motion.gif").stat().st_size < 2_000_000
    assert metrics["motion"]["token_accuracy"] == rec["token_accuracy"]
    assert math.isfinite(metrics["score"])
