"""Gait analysis (motionlm.motion.gait): every figure on hand-made motions of known geometry, plus
smoke runs on synthetic motions and on the real walks (KIT 395, the OpenSim walk)."""

from __future__ import annotations

import math
import re

import numpy as np
import pandas as pd
import pytest

from motionlm.errors import InvalidRecordError, ShapeError
from motionlm.motion import gait
from motionlm.motion.record import Motion, Skeleton, Surface, floor

from conftest import shared_path

FS = 100.0
T_END_S = 5.5
N_LAND = 9
H0_S, STEP_S, STANCE_S, DS_S, FIRST_LIFT_S = 0.9, 0.5, 0.6, 0.1, 0.5
STEP_M = 0.65
V0, AV, F_STEP = 1.3, 0.13, 2.0  # CoM forward speed v0 + av cos(2 pi f t)
BOB_M, SWAY_M = 0.045, 0.035
ARM_M = (0.30, 0.25, 0.08)
HEAD_M, HEAD_STRETCH_M = 0.25, 0.02
RAIL_Y, RAIL_Z, RAIL_R = 0.45, 0.9, 0.02
HOLD = (120, 180)  # LH frames [s, e) on the rail at P
FLICK = (350, 355)  # a 0.05 s LH contact: not a hold


def _frame(t_s: float) -> int:
    return int(round(t_s * FS))


def _walk(*, heading_deg: float = 30.0, beam: bool = False, skeleton: bool = True, truth: bool = True):
    """A walk of known geometry in a path frame (x forward, y left), turned by ``heading_deg`` and shifted.

    Standing start (LF at x=0, RF at x=0), LF lifts at 0.5 s; N_LAND landings every 0.5 s from
    0.9 s alternating LF, RF at x_k = 0.325 + 0.65 k; stance 0.6 s (double support 0.1 s per
    step); the last two landings stand to the end. Returns (motion, facts) with the construction.
    """
    T = int(round(T_END_S * FS)) + 1
    t = np.arange(T) / FS
    rng = np.random.default_rng(3)
    land_t = H0_S + STEP_S * np.arange(N_LAND)
    foot_k = np.arange(N_LAND) % 2  # 0 = LF, 1 = RF
    x_k = 0.325 + STEP_M * np.arange(N_LAND)
    if beam:
        y_k = np.where(foot_k == 0, 0.01, -0.01)
        y_k[3] = -0.09  # RF placed beside the beam (half width 0.05)
        y0 = {0: 0.025, 1: -0.025}
        z_sole = 0.1
    else:
        y_k = np.where(foot_k == 0, 0.06, -0.06) + rng.normal(0.0, 0.01, N_LAND)
        y0 = {0: 0.08, 1: -0.08}
        z_sole = 0.0
    feet, contact = {}, {}
    for k, name in enumerate(("LF", "RF")):
        ks = np.flatnonzero(foot_k == k)
        lift0 = FIRST_LIFT_S if k == 0 else H0_S + DS_S
        on = np.zeros(T, dtype=bool)
        on[:_frame(lift0)] = True
        key_t, key_p = [0.0, lift0], [(0.0, y0[k]), (0.0, y0[k])]
        for j in ks:
            last_two = j >= N_LAND - 2
            lift = T_END_S + 1.0 if last_two else land_t[j] + STANCE_S
            on[_frame(land_t[j]):(T if last_two else _frame(lift))] = True
            key_t += [land_t[j], min(lift, T_END_S + 1.0)]
            key_p += [(x_k[j], y_k[j])] * 2
        key_t, key_p = np.array(key_t), np.array(key_p)
        p = np.stack([np.interp(t, key_t, key_p[:, 0]), np.interp(t, key_t, key_p[:, 1]), np.full(T, z_sole)], axis=1)
        p[~on, 2] += 0.08  # swing foot lifted
        feet[name], contact[name] = p, on
    xc = V0 * t + AV / (2 * np.pi * F_STEP) * np.sin(2 * np.pi * F_STEP * t)
    yc = SWAY_M / 2 * np.sin(2 * np.pi * (F_STEP / 2) * t)
    zc = 0.95 + BOB_M / 2 * np.cos(2 * np.pi * F_STEP * t)
    com = np.stack([xc, yc, zc], axis=1)
    pelvis = np.stack([xc, yc, np.full(T, 0.95)], axis=1)
    neck = pelvis + [0.0, 0.0, 0.45]
    head = neck + np.stack([np.zeros(T), np.zeros(T), HEAD_M + HEAD_STRETCH_M * np.sin(2 * np.pi * 0.5 * t)], axis=1)
    sh = {"L": neck + [0.0, 0.2, 0.0], "R": neck + [0.0, -0.2, 0.0]}
    joints = {"pelvis": pelvis, "neck": neck, "head": head}
    parents = {"pelvis": None, "neck": "pelvis", "head": "neck"}
    hands = {}
    for s in "LR":
        e = sh[s] - [0.0, 0.0, ARM_M[0]]
        w = e - [0.0, 0.0, ARM_M[1]]
        hj = w - [0.0, 0.0, ARM_M[2]]
        joints.update({f"shoulder_{s}": sh[s], f"elbow_{s}": e, f"wrist_{s}": w, f"hand_{s}": hj})
        parents.update({f"shoulder_{s}": "neck", f"elbow_{s}": f"shoulder_{s}", f"wrist_{s}": f"elbow_{s}", f"hand_{s}": f"wrist_{s}"})
        hands[f"{s}H"] = hj.copy()
    P = np.array([2.0, RAIL_Y, RAIL_Z + RAIL_R + 0.015])
    Q = np.array([4.4, RAIL_Y, RAIL_Z + RAIL_R + 0.03])
    lh_on = np.zeros(T, dtype=bool)
    lh_on[slice(*HOLD)] = True
    lh_on[slice(*FLICK)] = True
    hands["LH"][slice(*HOLD)] = P
    hands["LH"][slice(*FLICK)] = Q

    th = np.deg2rad(heading_deg)
    R = np.array([[np.cos(th), -np.sin(th), 0.0], [np.sin(th), np.cos(th), 0.0], [0.0, 0.0, 1.0]])
    off = np.array([1.0, 2.0, 0.0]) if not beam else np.zeros(3)
    world = lambda p: np.asarray(p) @ R.T + off  # noqa: E731
    surfaces = [floor(), Surface(name="rail", kind="handrail", shape="segment", p0_m=tuple(world([0.5, RAIL_Y, RAIL_Z])),
                                 p1_m=tuple(world([4.5, RAIL_Y, RAIL_Z])), radius_m=RAIL_R)]
    if beam:
        surfaces.append(Surface(name="beam", kind="beam", shape="box", center_m=(2.5, 0.0, 0.1), half_extent_m=(3.1, 0.05)))
    names = tuple(joints)
    sk = Skeleton(names=names, parents=tuple(-1 if parents[n] is None else names.index(parents[n]) for n in names),
                  p_world_m=np.stack([world(joints[n]) for n in names], axis=1)) if skeleton else None
    pts = {"LF": world(feet["LF"]), "RF": world(feet["RF"]), "LH": world(hands["LH"]), "RH": world(hands["RH"]),
           "pelvis": world(pelvis)}
    tracks = {"LF": contact["LF"], "RF": contact["RF"], "LH": lh_on, "RH": np.zeros(T, dtype=bool)}
    motion = Motion(times_s=t, points_world_m=pts, com_world_m=world(com), R_world_body=np.tile(np.eye(3), (T, 1, 1)),
                    surfaces=tuple(surfaces), skeleton=sk, contacts_truth=tracks if truth else None,
                    meta={"source": "hand/walk", "task": "walk", "direction": "forward", "subject_height_m": 1.7})
    facts = dict(t=t, x_k=x_k, y_k=y_k, land_t=land_t, xc=xc, com=com, shoulder_L=sh["L"], P=P, Q=Q, tracks=tracks)
    return motion, facts


@pytest.fixture(scope="module")
def walk():
    return _walk()


@pytest.fixture(scope="module")
def walk_row(walk):
    return gait.measure_gait(walk[0])


# --------------------------------------------------------------------------------------------
# Steps, timing, CoM on the hand-made walk (turned 30 degrees, so "forward" must be found)
# --------------------------------------------------------------------------------------------


def test_identity_and_columns(walk_row):
    assert tuple(walk_row) == gait.PER_MOTION_COLUMNS
    assert walk_row["motion_id"] == "hand/walk" and walk_row["task"] == "walk" and walk_row["direction"] == "forward"
    assert walk_row["subject_height_m"] == 1.7 and walk_row["beam"] is False
    assert walk_row["contacts_from"] == "contacts_truth"


def test_steps_match_the_construction(walk, walk_row):
    _, f = walk
    walk_dur = f["land_t"][-1] - FIRST_LIFT_S
    assert walk_row["walk_t0_s"] == pytest.approx(FIRST_LIFT_S) and walk_row["walk_t1_s"] == pytest.approx(f["land_t"][-1])
    assert walk_row["n_steps"] == N_LAND
    assert walk_row["step_length_m"] == pytest.approx(STEP_M, abs=1e-9)
    assert walk_row["step_time_s"] == pytest.approx(STEP_S, abs=1e-9)
    assert walk_row["cadence_steps_per_min"] == pytest.approx(60 * N_LAND / walk_dur, rel=1e-9)
    assert walk_row["stance_frac"] == pytest.approx(STANCE_S / (2 * STEP_S), abs=1e-9)
    # double support: 0.1 s after each landing but the last, over the walking part
    assert walk_row["double_support_frac"] == pytest.approx((N_LAND - 1) * DS_S / walk_dur, abs=1e-9)
    x = f["xc"]
    i0, i1 = _frame(FIRST_LIFT_S), _frame(f["land_t"][-1])
    assert walk_row["speed_m_s"] == pytest.approx((x[i1] - x[i0]) / walk_dur, rel=1e-9)
    # widths: successive walking stance runs (the standing start and the two final stands left out)
    widths = np.abs(np.diff(f["y_k"][: N_LAND - 2]))
    assert walk_row["step_width_m"] == pytest.approx(np.median(widths), abs=1e-9)
    assert walk_row["step_width_sd_m"] == pytest.approx(np.std(widths, ddof=1), abs=1e-9)


def test_com_bob_sway_and_speed_swing(walk_row):
    assert walk_row["com_bob_m"] == pytest.approx(BOB_M, rel=0.01)
    assert walk_row["com_sway_m"] == pytest.approx(SWAY_M, rel=0.01)
    assert walk_row["com_speed_swing"] == pytest.approx(2 * AV / V0, rel=0.02)
    assert walk_row["com_speed_swing_floor"] == walk_row["com_speed_swing"]


def test_lowpass_keeps_gait_frequencies_and_removes_noise():
    t = np.arange(500) / FS
    slow = np.sin(2 * np.pi * 2.0 * t)
    fast = np.sin(2 * np.pi * 25.0 * t)
    out, how = gait.lowpass_zero_phase(np.stack([slow, fast], axis=1), FS, 6.0)
    inner = slice(50, -50)
    assert np.max(np.abs(out[inner, 0] - slow[inner])) < 2e-3, how
    assert np.max(np.abs(out[inner, 1])) < 0.01, how
    line = 1.3 * t  # a walk's forward position: no lag, no bending at the ends
    assert np.max(np.abs(gait.lowpass_zero_phase(line, FS)[0] - line)) < 1e-6


# --------------------------------------------------------------------------------------------
# Hands, reach, surfaces, bones
# --------------------------------------------------------------------------------------------


def test_holds_table(walk):
    motion, f = walk
    h = gait.holds(motion)
    assert tuple(h.columns) == gait.HOLD_COLUMNS
    assert len(h) == 1, "the 0.05 s flicker is not a hold"
    r = h.iloc[0]
    s, e = HOLD
    assert r["limb"] == "LH" and r["t0_s"] == pytest.approx(s / FS) and r["t1_s"] == pytest.approx(e / FS)
    assert r["hold_s"] == pytest.approx((e - s) / FS)
    com = f["com"]
    assert r["travel_m"] == pytest.approx(np.hypot(*(com[e - 1, :2] - com[s, :2])), abs=1e-9)
    arm = sum(ARM_M)
    d = np.linalg.norm(f["shoulder_L"] - f["P"], axis=1)
    assert r["reach_grasp"] == pytest.approx(d[s] / arm, abs=1e-9)
    assert r["reach_release"] == pytest.approx(d[e - 1] / arm, abs=1e-9)
    assert r["behind_at_release_m"] == pytest.approx(f["shoulder_L"][e - 1, 0] - f["P"][0], abs=1e-9)
    assert r["surface_distance_m_max"] == pytest.approx(0.015, abs=1e-9)


def test_reach_and_surface_figures(walk, walk_row):
    _, f = walk
    arm = sum(ARM_M)
    assert walk_row["arm_length_L_m"] == pytest.approx(arm) and walk_row["arm_length_R_m"] == pytest.approx(arm)
    on = f["tracks"]["LH"]
    hand = np.zeros((len(on), 3))
    hand[slice(*HOLD)] = f["P"]
    hand[slice(*FLICK)] = f["Q"]
    d = np.linalg.norm(f["shoulder_L"][on] - hand[on], axis=1)
    assert walk_row["hand_contact_frames"] == on.sum() == 65
    assert 0 < walk_row["reach_beyond_frames"] < on.sum()
    assert walk_row["reach_beyond_frames"] == int(np.sum(d > arm + 0.001))
    assert walk_row["reach_beyond_frac"] == pytest.approx(np.mean(d > arm + 0.001))
    assert walk_row["reach_max_ratio"] == pytest.approx(d.max() / arm)
    assert walk_row["hand_surface_dist_max_m"] == pytest.approx(0.03, abs=1e-9), "max over every hand-contact frame"
    assert walk_row["hold_n"] == 1 and walk_row["hold_s_median"] == pytest.approx(0.6)


def test_bones_find_the_stretching_one(walk_row):
    assert walk_row["bone_var_worst"] == "neck->head"
    assert walk_row["bone_var_m_max"] == pytest.approx(2 * HEAD_STRETCH_M, rel=1e-3)
    assert walk_row["bone_var_frac_max"] == pytest.approx(2 * HEAD_STRETCH_M / HEAD_M, rel=0.01)
    assert walk_row["bone_var_n_over"] == 1


def test_bone_variation_any_skeleton():
    p = np.zeros((3, 3, 3))
    p[:, 1, 0] = [1.0, 1.0, 1.0]
    p[:, 2, 0] = [1.5, 1.6, 1.55]  # bone b->c: 0.5, 0.6, 0.55
    bv = gait.bone_variation(Skeleton(names=("a", "b", "c"), parents=(-1, 0, 1), p_world_m=p))
    assert list(bv["bone"]) == ["a->b", "b->c"]
    assert bv["range_m"].tolist() == pytest.approx([0.0, 0.1])
    assert bv["var_frac"].tolist() == pytest.approx([0.0, 0.1 / 0.55])


def test_no_skeleton_gives_nan_not_guesses():
    motion, _ = _walk(skeleton=False)
    row = gait.measure_gait(motion)
    for col in ("arm_length_L_m", "reach_beyond_frac", "reach_max_ratio", "bone_var_frac_max", "bone_var_m_max"):
        assert math.isnan(row[col]), col
    assert row["hand_surface_dist_max_m"] == pytest.approx(0.03)
    assert gait.holds(motion)["reach_grasp"].isna().all()


def test_missing_elbow_gives_nan_arm():
    motion, _ = _walk()
    sk = motion.skeleton
    names = tuple("upper_L" if n == "elbow_L" else n for n in sk.names)
    m2 = Motion(times_s=motion.times_s, points_world_m=motion.points_world_m, com_world_m=motion.com_world_m,
                R_world_body=motion.R_world_body, surfaces=motion.surfaces,
                skeleton=Skeleton(names=names, parents=sk.parents, p_world_m=sk.p_world_m),
                contacts_truth=motion.contacts_truth, meta=motion.meta)
    row = gait.measure_gait(m2)
    assert math.isnan(row["arm_length_L_m"]) and row["arm_length_R_m"] == pytest.approx(sum(ARM_M))
    assert math.isnan(row["reach_max_ratio"])


def test_beam_figures():
    motion, _ = _walk(heading_deg=0.0, beam=True)
    row = gait.measure_gait(motion)
    assert row["beam"] is True
    assert row["beam_off_frames"] == _frame(STANCE_S)  # the one landing beside the beam, its whole stance
    assert row["beam_feet_gap_min_m"] == pytest.approx(0.05, abs=1e-9)  # the standing start, feet side by side
    assert math.isnan(row["com_speed_swing_floor"]) and np.isfinite(row["com_speed_swing"])
    assert math.isnan(_walk_row_nobeam()["beam_off_frames"])


def _walk_row_nobeam():
    return gait.measure_gait(_walk(heading_deg=0.0)[0])


# --------------------------------------------------------------------------------------------
# Contacts argument and errors
# --------------------------------------------------------------------------------------------


def test_contacts_argument_overrides_truth_and_errors_are_clear(walk):
    motion, f = walk
    no_hands = {k: f["tracks"][k] for k in ("LF", "RF")}
    row = gait.measure_gait(motion, no_hands, motion_id="x")
    assert row["motion_id"] == "x" and row["contacts_from"] == "argument" and row["hold_n"] == 0
    bare, _ = _walk(truth=False)
    with pytest.raises(InvalidRecordError, match="detect_contacts"):
        gait.measure_gait(bare)
    with pytest.raises(InvalidRecordError, match="LF"):
        gait.measure_gait(motion, {"RF": f["tracks"]["RF"]})
    with pytest.raises(ShapeError, match="RF"):
        gait.measure_gait(motion, {"LF": f["tracks"]["LF"], "RF": f["tracks"]["RF"][:-1]})


# --------------------------------------------------------------------------------------------
# Timing twins
# --------------------------------------------------------------------------------------------


def test_contact_intervals_and_timing_twins(walk):
    motion, _ = walk
    iv = gait.contact_intervals(motion)
    assert iv["LH"] == [pytest.approx((1.2, 1.8)), pytest.approx((3.5, 3.55))]
    assert iv["RH"] == []
    mirrored = {"LF": iv["RF"], "RF": iv["LF"], "LH": iv["RH"], "RH": iv["LH"]}
    shifted = {k: [(a + 0.005, b - 0.005) for a, b in v] for k, v in mirrored.items()}
    late = {k: [(a + 0.03, b + 0.03) for a, b in v] for k, v in mirrored.items()}
    short = dict(mirrored, RH=mirrored["RH"][:1])
    rows = [("a", "walk", "forward", iv), ("b", "walk", "reverse", shifted), ("c", "walk", "reverse", late),
            ("d", "walk", "forward", iv), ("e", "handrail", "reverse", shifted), ("f", "walk", "reverse", short),
            ("g", "walk", "reverse", iv)]
    pairs = {(p["motion_a"], p["motion_b"]): p["mirrored"] for p in gait.timing_twins(rows)}
    assert pairs == {("a", "b"): True, ("a", "g"): False, ("b", "d"): True, ("d", "g"): False}


# --------------------------------------------------------------------------------------------
# Literature, acceptance, report, figure
# --------------------------------------------------------------------------------------------


def test_literature_sources_are_quotes_of_gait_facts(shared_dir):
    text = re.sub(r"\s+", " ", (shared_dir / "docs" / "gait-facts.md").read_text())
    for r in gait.LITERATURE:
        assert r.source in text, r
    assert {r.figure for r in gait.LITERATURE if r.condition == "level"} >= {
        "step_length_m", "cadence_steps_per_min", "speed_m_s", "stance_frac", "double_support_frac",
        "step_width_m", "com_bob_m", "com_sway_m"}
    assert gait.literature_for("speed_m_s", "beam_handrail") == "0.300–0.700 (beam)"
    assert gait.literature_for("step_length_m", "walk") == "0.600–0.750 (level)"


def _accept_by_name(lines):
    return {a["name"].split(" (")[0]: a for a in lines}


def test_acceptance_passes_and_fails_on_known_values(walk_row):
    good = dict(walk_row, motion_id="w1", step_width_sd_m=0.008, com_bob_m=0.04)
    bad = dict(walk_row, motion_id="w2", task="handrail", hand_contact_frames=100, reach_beyond_frames=3)
    df = gait.gait_table([good, bad])
    holds_df = pd.DataFrame({"motion_id": ["w1"] * 20, "travel_m": np.linspace(0.2, 1.5, 20)})
    acc = _accept_by_name(gait.acceptance(df, holds_df, twins=[]))
    reach = acc["hand-contact frames beyond arm's length"]
    assert reach["value"] == pytest.approx((walk_row["reach_beyond_frames"] + 3) / (walk_row["hand_contact_frames"] + 100))
    assert reach["ok"] is False
    assert acc["body travel per hold, median"]["value"] == pytest.approx(np.median(np.linspace(0.2, 1.5, 20)))
    assert acc["body travel per hold, 95th percentile"]["ok"] is False
    assert acc["timing twins"]["value"] == 0 and acc["timing twins"]["ok"] is True
    assert acc["bone-length variation, worst bone"]["ok"] is False  # the stretching head bone
    assert acc["step-width SD within a plain-walk trial"]["ok"] is True
    assert acc["plain walking: CoM bob"]["ok"] is True
    assert acc["plain walking: cadence"]["ok"] is (80 <= walk_row["cadence_steps_per_min"] <= 125)
    assert acc["beam: foot-contact frames off the beam"]["ok"] is None  # no beam trial: nothing to check
    twins = _accept_by_name(gait.acceptance(df, holds_df, twins=[{"motion_a": "a", "motion_b": "b"}]))
    assert twins["timing twins"]["ok"] is False


def test_markdown_report(walk_row):
    df = gait.gait_table([walk_row, dict(walk_row, motion_id="w2")])
    ref = gait.gait_table([dict(walk_row, motion_id="KIT 395", task=None)])
    md = gait.gait_by_task_markdown(df, gait.holds(_walk()[0]), ref, twins=[])
    assert "## walk (2 motions, 1 holds)" in md
    assert "| step length (m) | 0.650 | 0.650–0.650 | 0.600–0.750 (level) | 0.650 |" in md
    assert "KIT 395" in md and "## Acceptance (whole corpus)" in md
    assert "**FAIL**" in md and "pass" in md


def test_plot_gait(tmp_path, walk_row, walk):
    from motionlm.viz.gait import plot_gait

    df = gait.gait_table([walk_row, dict(walk_row, motion_id="w2", task="handrail")])
    out = plot_gait(df, gait.holds(walk[0]), tmp_path / "gait.png")
    assert out.exists() and out.stat().st_size > 10_000


# --------------------------------------------------------------------------------------------
# Smoke runs: synthetic motions and the real walks
# --------------------------------------------------------------------------------------------


def test_synthetic_smoke():
    try:
        from motionlm.motion.synthetic import SyntheticConfig, generate_motions
    except ImportError as exc:  # the generator is being rewritten in the same tree
        pytest.skip(f"motionlm.motion.synthetic does not export SyntheticConfig/generate_motions: {exc}")
    motions = []
    for m in generate_motions(SyntheticConfig(trials_per_task=1), seed=0):
        if m.meta.get("task") in ("walk", "handrail", "beam_handrail"):
            motions.append(m)
    assert len(motions) == 3
    rows = [gait.measure_gait(m, m.contacts_truth) for m in motions]
    df = gait.gait_table(rows)
    assert df["step_length_m"].between(0.1, 1.2).all() and df["speed_m_s"].between(0.1, 2.5).all()
    assert df["double_support_frac"].between(0.0, 1.0).all() and df["arm_length_L_m"].between(0.4, 1.0).all()
    assert df.loc[df["task"] != "walk", "hold_n"].gt(0).all() and df["beam"].tolist() == [False, False, True]
    hd = pd.concat([gait.holds(m) for m in motions], ignore_index=True)
    assert tuple(hd.columns) == gait.HOLD_COLUMNS and len(hd) == df["hold_n"].sum()
    md = gait.gait_by_task_markdown(df, hd)
    assert "## beam_handrail" in md and "## Acceptance" in md


def test_kit_395_is_a_human_walk():
    from motionlm.motion.readers import read_motion
    from motionlm.segmentation.contacts import detect_contacts

    m = read_motion(shared_path("data", "real", "kit-mmm", "walking_medium01_motion395.xml"))
    row = gait.measure_gait(m, detect_contacts(m).tracks, motion_id="kit395")
    assert 0.7 <= row["speed_m_s"] <= 0.95  # 2.47 m in 3.17 s
    assert 0.5 <= row["step_length_m"] <= 0.8 and 0.5 <= row["step_time_s"] <= 0.8
    assert 75 <= row["cadence_steps_per_min"] <= 125
    assert 0.1 <= row["double_support_frac"] <= 0.35 and 0.55 <= row["stance_frac"] <= 0.7
    assert 0.02 <= row["com_bob_m"] <= 0.06 and 0.05 <= row["step_width_m"] <= 0.2
    assert 0.55 <= row["arm_length_L_m"] <= 0.8 and row["bone_var_frac_max"] < 0.02
    assert math.isnan(row["beam_off_frames"]) and row["hold_n"] == 0


def test_opensim_walk_and_its_partial_truth():
    from motionlm.motion.readers import read_motion
    from motionlm.segmentation.contacts import detect_contacts

    d = shared_path("data", "real", "opensim")
    m = read_motion(d / "rajagopal_walk.trc", grf=d / "rajagopal_walk_grf.mot")
    with pytest.raises(InvalidRecordError, match="force plates"):
        gait.measure_gait(m)  # the GRF truth covers the force plates only
    row = gait.measure_gait(m, detect_contacts(m).tracks, motion_id="opensim")
    assert 1.1 <= row["speed_m_s"] <= 1.4 and 0.6 <= row["step_length_m"] <= 0.8
    assert 0.5 <= row["step_time_s"] <= 0.65 and 0.6 <= row["arm_length_R_m"] <= 0.8
