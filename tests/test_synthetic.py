"""The synthetic supported-walking generator: kinematics, gait facts, contacts, determinism, config."""

from __future__ import annotations

import dataclasses
from collections import defaultdict

import numpy as np
import pandas as pd
import pytest

from motionlm.errors import ConfigError
from motionlm.motion.record import LIMBS, Motion
from motionlm.motion.synthetic import (
    SKELETON_NAMES,
    SyntheticConfig,
    generate_motions,
    generate_trial,
    trial_plan,
    trial_rngs,
)
from motionlm.motion.gait import acceptance, contact_intervals, gait_table, holds, measure_gait, timing_twins
from motionlm.segmentation.contacts import ContactTracks, detect_contacts

H = SyntheticConfig().body.subject_height_m


@pytest.fixture(scope="module")
def motions() -> list[Motion]:
    """The default corpus's 140 motions (seed 0), generated once for the module (about 0.5 s)."""
    return list(generate_motions(SyntheticConfig(), seed=0))


@pytest.fixture(scope="module")
def by_task(motions) -> dict[str, list[Motion]]:
    out = defaultdict(list)
    for m in motions:
        out[m.meta["task"]].append(m)
    return out


def _runs(track: np.ndarray) -> list[tuple[int, int]]:
    return ContactTracks.from_bool(np.arange(track.size, dtype=float), {"LF": track}).intervals("LF")


def _walking(m: Motion) -> slice:
    """Frames from the first foot lift-off to the last landing."""
    swing = ~m.contacts_truth["LF"] | ~m.contacts_truth["RF"]
    idx = np.flatnonzero(swing)
    return slice(int(idx[0]), int(idx[-1]) + 1)


# ---- the corpus design ---------------------------------------------------------------------


def test_default_corpus_is_seven_tasks_of_twenty_trials_half_each_direction(motions):
    assert len(motions) == 140
    tasks = defaultdict(lambda: defaultdict(int))
    for m in motions:
        tasks[m.meta["task"]][(m.meta["direction"], m.meta["lead_foot"])] += 1
    assert sorted(tasks) == sorted(["walk", "handrail", "table", "beam_handrail", "beam_table", "handrail_table",
                                    "beam_handrail_table"])
    for combos in tasks.values():
        assert dict(combos) == {("forward", "LF"): 5, ("reverse", "RF"): 5, ("forward", "RF"): 5, ("reverse", "LF"): 5}


def test_motion_records_carry_what_the_readers_give(motions):
    m = motions[25]
    for name in ("LF", "RF", "LH", "RH", "pelvis"):
        assert m.points_world_m[name].shape == (m.n_frames, 3)
    assert m.frame_rate_hz == pytest.approx(100.0)
    assert {"source", "task", "direction", "subject_height_m", "trial", "seed"} <= set(m.meta)
    assert m.surfaces[0].kind == "floor"
    assert m.skeleton is not None and m.skeleton.names == SKELETON_NAMES
    assert set(m.contacts_truth) == set(LIMBS)
    R = m.R_world_body
    assert np.allclose(np.einsum("tji,tjk->tik", R, R), np.eye(3), atol=1e-9)
    assert np.allclose(R[:, :, 2], [0, 0, 1])


def test_scene_geometry_is_realistic(by_task):
    for m in by_task["beam_handrail_table"]:
        kinds = {s.kind: s for s in m.surfaces}
        assert set(kinds) == {"floor", "beam", "handrail", "table"}
        beam = kinds["beam"]
        assert beam.center_m[2] == pytest.approx(0.10) and 2 * beam.half_extent_m[1] == pytest.approx(0.10)
        rail = kinds["handrail"]
        assert 0.86 <= rail.p0_m[2] + rail.radius_m <= 0.97
        table = kinds["table"]
        assert 0.72 <= table.center_m[2] <= 0.76
        # the hand supports span part of the walk, not all of it
        span = abs(rail.p1_m[0] - rail.p0_m[0])
        assert 0.25 * m.meta["walk_length_m"] < span < 0.8 * m.meta["walk_length_m"] and span > 0.5
        # handrail and table stand on opposite sides
        assert np.sign(rail.p0_m[1]) == -np.sign(table.center_m[1])


def test_reverse_trials_walk_the_other_way_and_see_supports_on_the_other_side(by_task):
    for m in by_task["handrail"]:
        dx = m.com_world_m[-1, 0] - m.com_world_m[0, 0]
        rail = next(s for s in m.surfaces if s.kind == "handrail")
        assert rail.p0_m[1] > 0  # the rail stands on the world's +y side in every trial
        if m.meta["direction"] == "forward":
            assert dx > 2.5 and m.contacts_truth["LH"].any() and not m.contacts_truth["RH"].any()
        else:
            assert dx < -2.5 and m.contacts_truth["RH"].any() and not m.contacts_truth["LH"].any()


def test_a_mirror_trial_replays_its_partner_with_left_and_right_swapped():
    by_task = defaultdict(list)
    for m in generate_motions(dataclasses.replace(SyntheticConfig(), trials_per_task=4, mirror_pairs=True), seed=0):
        by_task[m.meta["task"]].append(m)
    a, b = by_task["handrail_table"][2], by_task["handrail_table"][3]
    assert b.meta["mirror_of"] == a.meta["trial"]
    assert a.n_frames == b.n_frames
    for limb, mirror in (("LF", "RF"), ("RF", "LF"), ("LH", "RH"), ("RH", "LH")):
        assert np.array_equal(a.contacts_truth[limb], b.contacts_truth[mirror])
    # the body-frame shape vectors mirror too (y negated, L<->R), up to the measurement noise
    va = a.end_effectors_body_m().reshape(-1, 4, 3)
    vb = b.end_effectors_body_m().reshape(-1, 4, 3)[:, [1, 0, 3, 2]] * np.array([1.0, -1.0, 1.0])
    assert np.percentile(np.abs(va - vb), 95) < 0.015


# ---- gait facts (shared/docs/gait-facts.md) ---------------------------------------------------


def test_level_walking_cadence_speed_and_double_support_match_gait_facts(by_task):
    for m in by_task["walk"]:
        w = _walking(m)
        strikes = sorted(s for limb in ("LF", "RF") for s, e in _runs(m.contacts_truth[limb]) if s > 0)
        steps = np.diff(np.array(strikes) / m.frame_rate_hz)[1:-1]  # steady steps only
        cadence = 60.0 / np.median(steps)
        assert 95 <= cadence <= 130  # about 100-120 steps/min, plus the per-step jitter
        both = m.contacts_truth["LF"] & m.contacts_truth["RF"]
        ds_share = both[w].mean()
        assert 0.15 <= ds_share <= 0.32  # two double supports of about 10 % each (plus the gait start/end)
        q = (w.stop - w.start) // 4
        mid = m.com_world_m[w.start + q:w.stop - q, 0]  # the steady middle half of the walk
        speed = abs(mid[-1] - mid[0]) / ((mid.size - 1) / m.frame_rate_hz)
        assert 1.0 <= speed <= 1.5  # comfortable speed 1.2-1.4 m/s


def test_beam_walking_is_slower_shorter_narrower_and_longer_in_double_support(by_task):
    def figures(ms):
        out = []
        for m in ms:
            w = _walking(m)
            both = (m.contacts_truth["LF"] & m.contacts_truth["RF"])[w].mean()
            width = np.median(np.abs(m.points_world_m["LF"][:, 1] - m.points_world_m["RF"][:, 1]))
            out.append((m.meta["step_length_m"], m.meta["cadence_steps_per_min"], both, width))
        return np.mean(out, axis=0)

    level, beam = figures(by_task["walk"]), figures(by_task["beam_handrail"] + by_task["beam_table"])
    assert beam[0] < 0.75 * level[0] and beam[1] < 0.8 * level[1] and beam[2] > level[2] and beam[3] < 0.05
    for m in by_task["beam_table"]:
        stance = m.contacts_truth["LF"]
        z = m.points_world_m["LF"][stance, 2] - 0.10
        assert np.all(np.abs(z) < 0.04) and np.median(np.abs(z)) < 0.006  # on the beam's top (heel rise aside)


def test_soles_rest_on_their_surface_in_stance_and_clear_it_in_swing(by_task):
    for m in by_task["walk"][:6]:
        for limb in ("LF", "RF"):
            z = m.points_world_m[limb][:, 2]
            stance = m.contacts_truth[limb]
            # flat on the floor but for the heel rise of late stance (the sole point rises about
            # the ball of the foot by at most a quarter foot times sin(max_heel_rise_rad))
            assert np.all(np.abs(z[stance]) < 0.04)
            assert np.median(np.abs(z[stance])) < 0.006
            for s, e in _runs(~stance):
                assert z[s:e].max() > 0.05


def test_com_stands_at_about_055_h_and_bobs_and_sways_per_step(by_task):
    for m in by_task["walk"]:
        assert 0.54 * H <= m.com_world_m[0, 2] <= 0.60 * H
        w = _walking(m)
        mid = slice(w.start + (w.stop - w.start) // 4, w.stop - (w.stop - w.start) // 4)
        lands = np.flatnonzero(np.diff((m.contacts_truth["LF"] & m.contacts_truth["RF"]).astype(int)) == 1)
        lands = lands[(lands >= mid.start) & (lands < mid.stop)]
        bobs = [np.ptp(m.com_world_m[a:b, 2]) for a, b in zip(lands[:-1], lands[1:])]
        assert 0.025 <= np.median(bobs) <= 0.06  # about 4-5 cm per step (gait facts)
        assert 0.015 <= measure_gait(m)["com_sway_m"] <= 0.07  # a few cm per stride, over the stance foot


def test_walks_start_and_end_standing_feet_side_by_side_or_in_tandem_on_the_beam(motions):
    for m in motions[::7]:
        for t in (0, -1):
            lf, rf = m.points_world_m["LF"][t], m.points_world_m["RF"][t]
            if m.meta["beam"]:  # feet in tandem on the beam's line, never overlapping
                assert 0.2 <= abs(lf[0] - rf[0]) <= 0.45 and abs(lf[1] - rf[1]) < 0.05
            else:
                assert abs(lf[0] - rf[0]) < 0.02
            assert all(m.contacts_truth[limb][t] for limb in ("LF", "RF"))
            assert not m.contacts_truth["LH"][t] and not m.contacts_truth["RH"][t]


def test_holding_hands_sit_on_the_support_at_its_height(by_task):
    seen = set()
    for task in ("handrail", "table", "handrail_table"):
        for m in by_task[task]:
            for limb in ("LH", "RH"):
                hold = m.contacts_truth[limb]
                if not hold.any():
                    continue
                p = m.points_world_m[limb][hold]
                d = np.min([s.distance_m(p) for s in m.surfaces if s.kind in ("handrail", "table")], axis=0)
                assert np.all(d < 0.025)
                z = np.median(p[:, 2])
                kind = "handrail" if z > 0.82 else "table"
                seen.add(kind)
                assert (0.86 <= z <= 0.99) if kind == "handrail" else (0.72 <= z <= 0.78)
    assert seen == {"handrail", "table"}


def test_hands_are_placed_ahead_held_while_the_body_passes_and_regrasped(by_task):
    n_regrasped = 0
    travel = []
    for m in by_task["beam_handrail"]:
        limb = "LH" if m.meta["direction"] == "forward" else "RH"
        holds = _runs(m.contacts_truth[limb])
        assert len(holds) >= 1
        n_regrasped += len(holds) >= 2  # released and grasped again further on
        sh = m.skeleton.p_world_m[:, SKELETON_NAMES.index("shoulder_" + limb[0])]
        fwd = 1.0 if m.meta["direction"] == "forward" else -1.0
        for s, e in holds:
            hand = m.points_world_m[limb][s]
            assert fwd * (hand[0] - sh[s, 0]) > 0.05  # placed ahead of its shoulder
            travel.append(fwd * (sh[e - 1, 0] - sh[s, 0]))  # the body passes over the hand
            assert np.linalg.norm(hand - sh[e - 1]) < m.meta["arm_length_m"]  # released within reach
    assert min(travel) > 0 and np.median(travel) > 0.2
    assert n_regrasped >= 0.6 * len(by_task["beam_handrail"])


def test_hand_and_foot_contacts_change_at_different_moments(by_task):
    gaps = []
    for m in by_task["beam_handrail_table"]:
        foot_events = np.flatnonzero(np.diff(m.contacts_truth["LF"].astype(int)) != 0)
        foot_events = np.concatenate([foot_events, np.flatnonzero(np.diff(m.contacts_truth["RF"].astype(int)) != 0)])
        for limb in ("LH", "RH"):
            for ev in np.flatnonzero(np.diff(m.contacts_truth[limb].astype(int)) != 0):
                gaps.append(np.min(np.abs(foot_events - ev)))
    gaps = np.array(gaps)
    assert gaps.size > 100
    assert np.mean(gaps == 0) < 0.1  # not locked to the steps
    assert np.median(gaps) >= 5  # typically more than 50 ms apart


def test_free_arms_swing_opposite_to_the_legs(by_task):
    m = by_task["walk"][0]
    lh_x = m.end_effectors_body_m()[:, 6]
    lf_minus_rf = m.points_world_m["LF"][:, 0] - m.points_world_m["RF"][:, 0]
    w = _walking(m)
    assert np.corrcoef(lh_x[w], lf_minus_rf[w])[0, 1] < -0.8
    assert 0.1 <= np.ptp(lh_x[w]) <= 0.35


def test_skeleton_segments_keep_their_lengths(motions):
    m = motions[60]
    p = m.skeleton.p_world_m
    idx = {n: i for i, n in enumerate(SKELETON_NAMES)}
    for a, b, frac in (("hip_L", "knee_L", 0.245), ("shoulder_R", "elbow_R", 0.188)):
        length = np.linalg.norm(p[:, idx[a]] - p[:, idx[b]], axis=1)
        assert np.allclose(length, frac * H, atol=1e-6)
    assert np.allclose(p[:, idx["hand_L"]], m.points_world_m["LH"])


# ---- physical plausibility: speeds, accelerations, the table (docs/corpus.md, "Plausible motion") ----

#: The fastest a point of a walking person moves (m/s, frame to frame, noise included), by the
#: skeleton joints it covers; docs/corpus.md gives the published figures behind each.
SPEED_BOUNDS_M_S = {
    "hands": (("LH", "RH", "hand_L", "hand_R", "wrist_L", "wrist_R", "elbow_L", "elbow_R"), 6.0),
    "feet": (("LF", "RF", "ankle_L", "ankle_R", "toe_L", "toe_R"), 8.0),
    "trunk": (("pelvis", "hip_L", "hip_R", "neck", "head", "shoulder_L", "shoulder_R"), 2.5),
}
#: The largest frame-to-frame acceleration (m/s^2, noise included) of a hand; a one-frame step of
#: a few centimetres reads thousands.
HAND_ACCEL_BOUND_M_S2 = 150.0


def _point_paths(m: Motion) -> dict[str, np.ndarray]:
    paths = {name: m.skeleton.p_world_m[:, j] for j, name in enumerate(SKELETON_NAMES)}
    paths.update(m.points_world_m)
    return paths


def _fastest(m: Motion, names) -> tuple[float, str]:
    paths = _point_paths(m)
    speeds = {n: float(np.max(np.linalg.norm(np.diff(paths[n], axis=0), axis=1)) * m.frame_rate_hz) for n in names}
    name = max(speeds, key=speeds.get)
    return speeds[name], name


def test_no_joint_sinks_into_the_floor(motions):
    """Every skeleton joint stays above the floor (a little measurement noise aside): a rigid foot
    whose heel rises about the ball must not push a toe point below the ground."""
    worst = sorted((float(m.skeleton.p_world_m[..., 2].min()), m.meta["source"]) for m in motions)[:3]
    assert worst[0][0] > -0.01, worst


@pytest.mark.parametrize("group", sorted(SPEED_BOUNDS_M_S))
def test_no_point_of_the_body_moves_faster_than_a_person(motions, group):
    names, bound = SPEED_BOUNDS_M_S[group]
    too_fast = [(m.meta["source"], *_fastest(m, names)) for m in motions]
    too_fast = [row for row in too_fast if row[1] > bound]
    assert not too_fast, too_fast


def test_knees_move_no_faster_than_in_walking(motions):
    assert max(_fastest(m, ("knee_L", "knee_R"))[0] for m in motions) <= 6.0


def _knee_flex_rad(m: Motion, suffix: str) -> np.ndarray:
    p = m.skeleton.p_world_m
    idx = {n: i for i, n in enumerate(SKELETON_NAMES)}
    thigh = p[:, idx[f"knee_{suffix}"]] - p[:, idx[f"hip_{suffix}"]]
    shank = p[:, idx[f"ankle_{suffix}"]] - p[:, idx[f"knee_{suffix}"]]
    cos = np.sum(thigh * shank, axis=1) / np.linalg.norm(thigh, axis=1) / np.linalg.norm(shank, axis=1)
    return np.arccos(np.clip(cos, -1.0, 1.0))


def test_knees_never_straighten_and_flex_through_pre_swing_as_in_walking(by_task):
    """Winter's knee in level walking: about 5-10 deg at its straightest in stance, about 40 deg at
    toe-off, about 60 deg at its peak in swing; the straight knee (the IK's singularity) never."""
    least = SyntheticConfig().body.min_knee_flex_rad
    at_toe_off, peaks = [], []
    for m in by_task["walk"]:
        for limb, suffix in (("LF", "L"), ("RF", "R")):
            flex = _knee_flex_rad(m, suffix)
            assert flex.min() >= least - 1e-6
            stance = m.contacts_truth[limb]
            for s, e in _runs(~stance):
                at_toe_off.append(flex[s])
                peaks.append(flex[s:e].max())
    assert 25 <= np.degrees(np.median(at_toe_off)) <= 55  # seed 0: 31
    assert 55 <= np.degrees(np.median(peaks)) <= 75  # seed 0: 64


def test_hands_never_jump_no_acceleration_spike(motions):
    worst = []
    for m in motions:
        for h in ("LH", "RH"):
            a = np.linalg.norm(np.diff(m.points_world_m[h], n=2, axis=0), axis=1) * m.frame_rate_hz ** 2
            worst.append((float(a.max()), m.meta["source"], h))
    assert max(worst)[0] <= HAND_ACCEL_BOUND_M_S2, sorted(worst)[-5:]


def test_no_hand_enters_a_table(by_task):
    """A hand that is not holding is never below a table's top over its footprint (hand centre
    and wrist), and a holding hand rests on the top; the default corpus reaches every table task."""
    checked = 0
    for task in ("table", "beam_table", "handrail_table", "beam_handrail_table"):
        for m in by_task[task]:
            paths = _point_paths(m)
            for table in (s for s in m.surfaces if s.kind == "table"):
                (cx, cy, top), (hx, hy) = table.center_m, table.half_extent_m
                for limb, joints in (("LH", ("hand_L", "wrist_L")), ("RH", ("hand_R", "wrist_R"))):
                    hold = m.contacts_truth[limb]
                    for name in joints:
                        p = paths[name]
                        over = (np.abs(p[:, 0] - cx) <= hx) & (np.abs(p[:, 1] - cy) <= hy)
                        inside = over & (p[:, 2] < top) & ~hold
                        assert not inside.any(), (m.meta["source"], name, np.flatnonzero(inside)[:5])
                    p = paths[limb]
                    on_top = hold & (np.abs(p[:, 0] - cx) <= hx) & (np.abs(p[:, 1] - cy) <= hy)
                    assert np.all(np.abs(p[on_top, 2] - top) < 0.02)
                    checked += int(on_top.any())
    assert checked >= 50


# ---- contacts_truth vs the detector ---------------------------------------------------------


def test_the_detector_recovers_the_generators_contact_schedule(motions):
    errors = []
    agree = []
    mismatched = []
    for m in motions[::4]:
        tracks = detect_contacts(m)
        truth = ContactTracks.from_bool(m.times_s, m.contacts_truth)
        for limb in LIMBS:
            if len(tracks.intervals(limb)) != len(truth.intervals(limb)):
                # the detector's resting-offset calibration for hands (up to 0.15 m, for marker-based
                # wrists) can read a free hand hanging steadily beside a table it barely reaches as a
                # contact: known, documented in docs/corpus.md; it must stay rare
                mismatched.append((m.meta["source"], limb))
                continue
            for det, ref in zip(tracks.events_s(limb), truth.events_s(limb)):
                errors.extend(np.abs(det - ref))
            agree.append(np.mean(tracks.tracks[limb] == m.contacts_truth[limb]))
    assert len(mismatched) <= 0.02 * 4 * len(motions[::4]), mismatched
    assert all(limb in ("LH", "RH") for _, limb in mismatched)
    assert np.max(errors) <= 0.2 and np.median(errors) <= 0.05
    assert np.mean(agree) > 0.95


# ---- determinism ----------------------------------------------------------------------------


def test_same_seed_same_motion_other_seed_other_motion():
    cfg = dataclasses.replace(SyntheticConfig(), trials_per_task=2)
    a = list(generate_motions(cfg, seed=5))
    b = list(generate_motions(cfg, seed=5))
    c = list(generate_motions(cfg, seed=6))
    for x, y in zip(a, b):
        assert np.array_equal(x.points_world_m["LF"], y.points_world_m["LF"])
        assert np.array_equal(x.com_world_m, y.com_world_m) and x.meta == y.meta
    assert not np.array_equal(a[0].points_world_m["LH"], c[0].points_world_m["LH"])


def test_a_trial_does_not_depend_on_how_many_trials_are_generated():
    small = list(generate_motions(dataclasses.replace(SyntheticConfig(), trials_per_task=2), seed=1))
    large = list(generate_motions(dataclasses.replace(SyntheticConfig(), trials_per_task=6), seed=1))
    assert np.array_equal(small[2].com_world_m, large[6].com_world_m)  # task 1, trial 0 in both


def test_generate_trial_takes_its_randomness_from_the_generator_passed_in():
    cfg = SyntheticConfig()
    spec = trial_plan(cfg)[40]
    m1 = generate_trial(cfg, spec, rng=np.random.default_rng(1))
    m2 = generate_trial(cfg, spec, rng=np.random.default_rng(1))
    m3 = generate_trial(cfg, spec, rng=np.random.default_rng(2))
    assert np.array_equal(m1.points_world_m["RH"], m2.points_world_m["RH"])
    assert not np.array_equal(m1.points_world_m["RH"], m3.points_world_m["RH"])
    d1, n1 = trial_rngs(0, spec)
    assert d1.random() != n1.random()


# ---- configuration --------------------------------------------------------------------------


def test_the_yaml_holds_every_parameter_at_its_library_default():
    from conftest import compose_app

    d = compose_app("prepare")["data"]
    assert d.pop("source") == "synthetic" and d.pop("n_motions") is None
    assert SyntheticConfig.from_dict(d) == SyntheticConfig()
    assert set(d) == set(SyntheticConfig().to_dict())
    for group in ("geometry", "hands", "body"):
        assert set(d[group]) == set(SyntheticConfig().to_dict()[group])


@pytest.mark.parametrize("override, fragment", [
    ({"trials_per_task": 0}, "data.trials_per_task"),
    ({"trial_count": 3}, "data.trial_count: Key 'trial_count' not in 'SyntheticConfig'"),
    ({"geometry": {"table_height_m": [0.8, 0.7]}}, "data.geometry.table_height_m: expected low <= high"),
    ({"geometry": {"table_heigth_m": [0.7, 0.8]}}, "data.geometry.table_heigth_m: Key 'table_heigth_m' not in 'GeometryParams'"),
    ({"geometry": {"walk_length_m": "long"}}, "data.geometry.walk_length_m: Invalid value assigned"),
    ({"noise_std_m": -0.001}, "data.noise_std_m: expected a non-negative number"),
    ({"frame_rate_hz": 10.0}, "data.frame_rate_hz"),
    ({"tasks": {"odd": {"gait": "running", "beam": False, "supports": []}}}, "data.tasks.odd.gait: 'running'"),
    ({"tasks": {"odd": {"gait": "level", "beam": False, "supports": ["wall"]}}}, "'wall' is not a hand support"),
    ({"tasks": {"odd": {"gait": "level", "beam": "maybe", "supports": []}}}, "data.tasks.odd.beam: Value 'maybe' is not a valid bool"),
    ({"hands": {"ipsilateral_frac": 1.5}}, "data.hands.ipsilateral_frac"),
    ({"body": {"subject_height_m": 17.5}}, "data.body.subject_height_m"),
    ({"body": {"toe_off_knee_flex_rad": 0.1}}, "data.body: expected min_knee_flex_rad <= toe_off_knee_flex_rad"),
    ({"body": {"toe_off_pitch_rad": 0.9}}, "data.body.toe_off_pitch_rad: expected 0 <= x <= max_heel_rise_rad"),
    ({"gaits": {"new": {"cadence_steps_per_min": [100, 120]}}}, "data.gaits.new.step_length_m: Structured config of type `GaitParams` has missing mandatory value"),
    ({"gaits": {"level": {"step_length_m": [0.6]}}}, "data.gaits.level.step_length_m: expected 2 values [low, high], got [0.6]"),
    ({"noise_std_m": "abc"}, "data.noise_std_m: Value 'abc' of type 'str' could not be converted to Float"),
])
def test_bad_config_values_raise_config_error_naming_the_key(override, fragment):
    with pytest.raises(ConfigError) as exc:
        SyntheticConfig.from_dict(override)
    assert fragment in str(exc.value)


def test_a_bad_seed_is_a_config_error():
    with pytest.raises(ConfigError, match="seed: expected a non-negative integer"):
        next(generate_motions(seed=-1))


# ---- invariants over seeds and tasks (hypothesis) -----------------------------------------------

from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(min_value=0, max_value=2**31 - 1), index=st.integers(min_value=0, max_value=139))
def test_every_trial_keeps_the_contact_invariants(seed, index):
    cfg = SyntheticConfig()
    spec = trial_plan(cfg)[index]
    draws, noise = trial_rngs(seed, spec)
    m = generate_trial(cfg, spec, rng=draws, noise_rng=noise, seed=seed)
    truth = m.contacts_truth
    assert (truth["LF"] | truth["RF"]).all()  # walking: a foot always supports the body
    ground = 0.10 if cfg.tasks[spec.task].beam else 0.0
    for limb in ("LF", "RF"):
        assert np.all(np.abs(m.points_world_m[limb][truth[limb], 2] - ground) < 0.04)  # heel rise included
    hand_surfaces = [s for s in m.surfaces if s.kind in ("handrail", "table")]
    for limb in ("LH", "RH"):
        if truth[limb].any():
            d = np.min([s.distance_m(m.points_world_m[limb][truth[limb]]) for s in hand_surfaces], axis=0)
            assert np.all(d < 0.025)
        assert not truth[limb][0] and not truth[limb][-1]
    assert np.all(np.isfinite(m.com_world_m)) and np.all(np.diff(m.times_s) > 0)


# ---- physics and the issue-9 bounds, measured by the gait module --------------------------------


@pytest.fixture(scope="module")
def small_corpus_gait():
    """A small corpus of another seed (28 motions), measured on the generator's contact truth."""
    ms = list(generate_motions(dataclasses.replace(SyntheticConfig(), trials_per_task=4), seed=11))
    rows = gait_table([measure_gait(m) for m in ms])
    hold_rows = pd.concat([holds(m) for m in ms], ignore_index=True)
    twins = timing_twins([(m.meta["source"], m.meta["task"], m.meta["direction"], contact_intervals(m)) for m in ms])
    return ms, rows, hold_rows, twins


ISSUE9_CHECKS = [
    "hand-contact frames beyond arm's length (share)", "bone-length variation, worst bone (max-min)/median",
    "body travel per hold, median", "body travel per hold, 95th percentile",
    "CoM forward-speed swing per floor step (worst motion's median)", "step-width SD within a plain-walk trial (smallest)",
    "timing twins (same task, opposite direction, same contact timing)",
    "hand distance to the supporting surface while holding (max)", "beam: foot-contact frames off the beam",
    "beam: feet apart in double support on the beam (smallest)",
    "plain walking: step length (median of trials; all trials within)",
    "plain walking: cadence (median of trials; all trials within)",
    "plain walking: double support (median of trials; all trials within)",
    "plain walking: CoM bob (median of trials; all trials within)",
]


@pytest.mark.parametrize("name", ISSUE9_CHECKS)
def test_a_small_corpus_meets_each_bound_of_the_issue(small_corpus_gait, name):
    _, rows, hold_rows, twins = small_corpus_gait
    checks = {c["name"]: c for c in acceptance(rows, hold_rows, twins)}
    assert checks[name]["ok"] is True, checks[name]


def test_every_bone_keeps_its_length_and_every_point_is_a_skeleton_point(small_corpus_gait):
    ms = small_corpus_gait[0]
    for m in ms:
        p = m.skeleton.p_world_m
        for j, parent in enumerate(m.skeleton.parents):
            if parent >= 0:
                length = np.linalg.norm(p[:, j] - p[:, parent], axis=1)
                assert np.ptp(length) < 1e-9, (m.meta["source"], SKELETON_NAMES[j])
        assert np.allclose(p[:, SKELETON_NAMES.index("hand_R")], m.points_world_m["RH"])
        assert np.allclose(p[:, SKELETON_NAMES.index("pelvis")], m.points_world_m["pelvis"])
        # the sole point is a fixed point of the rigid foot: its distance to ankle and toe is constant
        for f, s in (("LF", "L"), ("RF", "R")):
            for joint in ("ankle_", "toe_"):
                d = np.linalg.norm(m.points_world_m[f] - p[:, SKELETON_NAMES.index(joint + s)], axis=1)
                assert np.ptp(d) < 1e-9
        assert sum(m.meta["ik_clamped_frames"][f] for f in ("LF", "RF")) == 0  # the legs never had to be pulled in


def test_holding_hands_never_slide_and_stay_within_reach(small_corpus_gait):
    for m in small_corpus_gait[0]:
        for limb, s in (("LH", "L"), ("RH", "R")):
            sh = m.skeleton.p_world_m[:, SKELETON_NAMES.index("shoulder_" + s)]
            for a, b in _runs(m.contacts_truth[limb]):
                p = m.points_world_m[limb][a:b]
                assert np.max(np.linalg.norm(p - p[0], axis=1)) < 0.015  # fixed in the world (noise only)
                assert np.max(np.linalg.norm(p - sh[a:b], axis=1)) < 0.95 * m.meta["arm_length_m"]


def test_trials_are_independent_unless_mirroring_is_asked_for():
    cfg = dataclasses.replace(SyntheticConfig(), trials_per_task=2)
    ms = list(generate_motions(cfg, seed=0))
    assert all(m.meta["mirror_of"] is None for m in ms)
    assert len({m.meta["group"] for m in ms}) == len(ms)
    for a, b in zip(ms[::2], ms[1::2]):  # a reverse trial is no replay of the forward one
        assert a.n_frames != b.n_frames or not np.array_equal(a.contacts_truth["LF"], b.contacts_truth["RF"])
    mirrored = list(generate_motions(dataclasses.replace(cfg, mirror_pairs=True), seed=0))
    assert [m.meta["group"] for m in mirrored[:2]] == ["walk/00", "walk/00"]
    assert len(timing_twins([(m.meta["source"], m.meta["task"], m.meta["direction"], contact_intervals(m))
                             for m in mirrored])) == len(mirrored) // 2


def test_several_subjects_walk_with_their_own_proportions():
    cfg = dataclasses.replace(SyntheticConfig(), trials_per_task=3, subject_heights_m=(1.55, 1.75, 1.95),
                              tasks={"walk": SyntheticConfig().tasks["walk"], "table": SyntheticConfig().tasks["table"]})
    ms = list(generate_motions(cfg, seed=2))
    heights = [m.meta["subject_height_m"] for m in ms]
    assert heights == [1.55, 1.75, 1.95] * 2
    for m in ms:
        H = m.meta["subject_height_m"]
        p = m.skeleton.p_world_m
        thigh = np.linalg.norm(p[:, SKELETON_NAMES.index("hip_L")] - p[:, SKELETON_NAMES.index("knee_L")], axis=1)
        assert np.allclose(thigh, 0.245 * H)
        assert m.meta["arm_length_m"] == pytest.approx((0.188 + 0.145 + 0.054) * H)
        g = measure_gait(m)
        assert g["reach_beyond_frac"] == 0 or np.isnan(g["reach_beyond_frac"])
        if m.meta["task"] == "table":
            assert m.contacts_truth["LH"].any() or m.contacts_truth["RH"].any()  # the table is reached at every height
    with pytest.raises(ConfigError, match="subject_heights_m"):
        SyntheticConfig(subject_heights_m=(3.0,))


def test_the_com_speed_varies_within_a_step_as_in_walking_not_in_surges(by_task):
    swings = [measure_gait(m)["com_speed_swing"] for m in by_task["walk"]]
    assert 0.1 <= np.median(swings) <= 0.35  # the planned +-5-9 % plus noise, not the 107 % of the old surges
