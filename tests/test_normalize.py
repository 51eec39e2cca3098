"""Recordings as users bring them: treadmills, tilted or drifting floors, BVH units and root offsets,
hands planted while the wrist turns (motionlm.motion.normalize, the BVH reader, the contact detector)."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest

from conftest import shared_path
from motionlm.errors import ConfigError, MotionFormatError
from motionlm.motion import LIMBS, Motion, floor, read_motion
from motionlm.motion.normalize import NormaliseConfig, estimate_floor, normalise_motion
from motionlm.motion.readers._common import LENGTH_UNITS_M, infer_length_unit
from motionlm.motion.readers.trc import read_trc
from motionlm.motion.record import Skeleton
from motionlm.motion.synthetic import generate_motions
from motionlm.segmentation import ContactConfig, detect_contacts

TOLERANCE_S = 0.050
BELT_M_S = 1.1


def opensim(*name: str):
    return shared_path("data", "real", "opensim", *name)


@pytest.fixture(scope="module")
def walk() -> Motion:
    return read_motion(opensim("rajagopal_walk.trc"), grf=opensim("rajagopal_walk_grf.mot"))


def moved(m: Motion, f) -> Motion:
    """``m`` with ``f`` applied to every (T, ..., 3) position (points, CoM, skeleton)."""
    sk = m.skeleton
    return dataclasses.replace(m, points_world_m={k: f(v) for k, v in m.points_world_m.items()},
                               com_world_m=f(m.com_world_m),
                               skeleton=Skeleton(names=sk.names, parents=sk.parents, p_world_m=f(sk.p_world_m)))


def per_frame(m: Motion, d):
    """(T, 3) displacements broadcast to a (T, ..., 3) array."""
    return lambda p: p + d.reshape((m.n_frames,) + (1,) * (p.ndim - 2) + (3,))


def assert_plate_stances_kept(motion: Motion, plates: Motion) -> None:
    """Every force-plate stance of ``plates`` (the reader's GRF truth) is one unbroken detected
    contact of ``motion`` that starts and ends within 50 ms of the plate's."""
    tracks = detect_contacts(motion)
    t = tracks.times_s
    for limb, stances in plates.meta["contacts_truth_intervals_s"].items():
        for on_s, off_s in stances:
            spans = [(t[s], t[e - 1]) for s, e in tracks.intervals(limb) if t[s] <= off_s and t[e - 1] >= on_s]
            assert len(spans) == 1, f"{limb} stance {on_s}-{off_s} s is covered by {spans}"
            assert abs(spans[0][0] - on_s) <= TOLERANCE_S and abs(spans[0][1] - off_s) <= TOLERANCE_S, (limb, spans)


def write_treadmill_trc(tmp_path, belt_m_s: float):
    """The Rajagopal walk as if on a treadmill: every marker moved back by belt_m_s * t along the
    walk (file x, mm), written as a TRC file."""
    lines = opensim("rajagopal_walk.trc").read_text().splitlines()
    out = []
    for i, line in enumerate(lines):
        f = line.split("\t")
        if i >= 5 and len(f) > 2 and f[0].strip():
            t = float(f[1])
            for j in range(2, len(f), 3):  # X of each marker triple
                if f[j].strip():
                    f[j] = f"{float(f[j]) - 1000.0 * belt_m_s * t:.3f}"
        out.append("\t".join(f))
    p = tmp_path / "treadmill_walk.trc"
    p.write_text("\n".join(out) + "\n")
    return p


# --------------------------------------------------------------------------------------------
# Identity where nothing is off
# --------------------------------------------------------------------------------------------


def test_synthetic_motions_come_out_unchanged_with_the_metadata_written():
    for m in itertools.islice(generate_motions(seed=0), 6):
        n = normalise_motion(m)
        for name, p in m.points_world_m.items():
            np.testing.assert_array_equal(n.points_world_m[name], p)
        np.testing.assert_array_equal(n.com_world_m, m.com_world_m)
        np.testing.assert_array_equal(n.R_world_body, m.R_world_body)
        assert [s.to_dict() for s in n.surfaces] == [s.to_dict() for s in m.surfaces]
        assert n.meta["floor"]["estimated"] and not n.meta["floor"]["applied"]
        assert abs(n.meta["floor"]["height_m"]) < 0.01 and n.meta["floor"]["tilt_deg"] < 0.5
        assert n.meta["treadmill"] == {"detected": False, "belt_velocity_m_s": None, "given": False}
        assert n.meta["units"] == "m" and n.meta["units_inferred"] is False


def test_the_opensim_walk_keeps_its_force_plate_result_after_normalising(walk):
    n = normalise_motion(walk)
    assert not n.meta["treadmill"]["detected"]
    assert n.meta["floor"]["tilt_deg"] < 0.5 and n.meta["units"] == "mm" and n.meta["units_inferred"] is False
    assert_plate_stances_kept(n, walk)


# --------------------------------------------------------------------------------------------
# Treadmill
# --------------------------------------------------------------------------------------------


def test_a_treadmill_version_of_the_opensim_walk_gives_the_plate_events_within_50_ms(tmp_path, walk):
    tm = read_trc(write_treadmill_trc(tmp_path, BELT_M_S), grf=opensim("rajagopal_walk_grf.mot"))
    n = normalise_motion(tm)
    tread = n.meta["treadmill"]
    assert tread["detected"] and not tread["given"]
    np.testing.assert_allclose(tread["belt_velocity_m_s"], [-BELT_M_S, 0.0, 0.0], atol=0.05)
    assert_plate_stances_kept(n, walk)
    # in the belt frame the pelvis advances as overground
    np.testing.assert_allclose(n.points_world_m["pelvis"], walk.points_world_m["pelvis"], atol=0.05)


def test_a_given_belt_velocity_is_used_and_a_backwards_walking_frame_is_fixed(tmp_path, walk):
    # a belt faster than the walk: the subject drifts back, so the reader's walking frame faces -x
    tm = read_trc(write_treadmill_trc(tmp_path, 1.4), grf=opensim("rajagopal_walk_grf.mot"), body_frame="walking")
    assert tm.R_world_body[0, 0, 0] < -0.9
    n = normalise_motion(tm, {"treadmill": "on", "belt_velocity_m_s": [-1.4, 0.0, 0.0]})
    assert n.meta["treadmill"] == {"detected": True, "belt_velocity_m_s": [-1.4, 0.0, 0.0], "given": True}
    assert n.R_world_body[0, 0, 0] > 0.99
    assert_plate_stances_kept(n, walk)
    assert normalise_motion(tm).meta["treadmill"]["detected"]  # and the estimate finds it too


def test_an_overground_walk_with_treadmill_off_is_left_alone(walk):
    n = normalise_motion(walk, NormaliseConfig(treadmill="off", floor="off"))
    np.testing.assert_array_equal(n.points_world_m["LF"], walk.points_world_m["LF"])
    assert n.meta["floor"]["estimated"] is False and n.meta["treadmill"]["detected"] is False


def test_config_errors_name_the_option():
    with pytest.raises(ConfigError, match="treadmill is 'off'"):
        NormaliseConfig(treadmill="off", belt_velocity_m_s=(-1.0, 0.0, 0.0))
    with pytest.raises(ConfigError, match="floor must be one of"):
        NormaliseConfig(floor="plane")
    with pytest.raises(ConfigError, match="belt_speed"):
        NormaliseConfig.from_dict({"belt_speed": 1.0})


# --------------------------------------------------------------------------------------------
# Floors
# --------------------------------------------------------------------------------------------


def test_a_floor_tilted_by_1_5_degrees_is_found_and_levelled(walk):
    a = np.radians(1.5)
    R = np.array([[np.cos(a), 0.0, -np.sin(a)], [0.0, 1.0, 0.0], [np.sin(a), 0.0, np.cos(a)]])  # rises 8 cm over the walk
    tilted = moved(walk, lambda p: p @ R.T)
    est = estimate_floor(tilted)
    assert est is not None and est.tilt_deg == pytest.approx(1.5, abs=0.2)
    n = normalise_motion(tilted)
    assert n.meta["floor"]["applied"] and n.meta["floor"]["normal"][0] < -0.02
    assert np.allclose(n.R_world_body[:, :, 2], [0.0, 0.0, 1.0])  # body frames re-levelled
    assert_plate_stances_kept(n, walk)


def test_a_floor_drifting_5_cm_along_the_walk_loses_no_stance(walk):
    drift = np.zeros((walk.n_frames, 3))
    drift[:, 2] = 0.05 * walk.times_s / walk.times_s[-1]  # a marker calibration drifting 5 cm
    n = normalise_motion(moved(walk, per_frame(walk, drift)))
    assert n.meta["floor"]["applied"]
    assert_plate_stances_kept(n, walk)


def test_a_floor_half_a_metre_off_is_moved_to_z_0(walk):
    high = moved(walk, per_frame(walk, np.tile([0.0, 0.0, 0.5], (walk.n_frames, 1))))  # e.g. a lab origin on a platform
    assert not detect_contacts(high).tracks["LF"].any()
    n = normalise_motion(high)
    assert n.meta["floor"]["height_m"] == pytest.approx(0.5 + 0.03, abs=0.02)  # the heel marker rests ~3 cm up
    assert next(s for s in n.surfaces if s.kind == "floor").height_m == 0.0
    assert_plate_stances_kept(n, walk)


# --------------------------------------------------------------------------------------------
# Units and BVH root offsets
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("unit", sorted(LENGTH_UNITS_M))
@pytest.mark.parametrize("size_m", [1.1, 1.75, 2.2])  # a crouching clip, an adult, a raised arm
def test_the_unit_whose_body_size_is_human_and_nearest_an_adult_is_inferred(unit, size_m, tmp_path):
    assert infer_length_unit(size_m / LENGTH_UNITS_M[unit], path=tmp_path / "x") == unit


def test_a_body_that_is_human_in_no_unit_asks_for_units(tmp_path):
    with pytest.raises(MotionFormatError, match=r"x: cannot infer the length unit.*pass units="):
        infer_length_unit(1e-4, path=tmp_path / "x")


def standing_bvh(scale: float, *, n_frames: int = 40) -> str:
    """A humanoid standing still (y up, facing +z), hips 100 cm up, lengths in cm * ``scale``; the
    root OFFSET is its rest position (as Blender and MotionBuilder write it) and the root's
    position channels are absolute."""
    def joint(name, off, children=""):
        x, y, z = (v * scale for v in off)
        return f"JOINT {name}\n{{\nOFFSET {x:g} {y:g} {z:g}\nCHANNELS 3 Zrotation Xrotation Yrotation\n{children}}}\n"

    end = f"End Site\n{{\nOFFSET 0 {-5 * scale:g} 0\n}}\n"
    legs = "".join(joint(f"{s}UpLeg", (x, 0, 0), joint(f"{s}Leg", (0, -45, 0), joint(f"{s}Foot", (0, -45, 0),
                   joint(f"{s}ToeBase", (0, -5, 12), end)))) for s, x in (("Left", 10), ("Right", -10)))
    arms = "".join(joint(f"{s}Arm", (18 * k, 45, 0), joint(f"{s}ForeArm", (28 * k, 0, 0), joint(f"{s}Hand", (25 * k, 0, 0), end)))
                   for s, k in (("Left", 1), ("Right", -1)))
    spine = joint("Spine", (0, 10, 0), arms + joint("Head", (0, 55, 0), end))
    text = (f"HIERARCHY\nROOT Hips\n{{\nOFFSET 0 {100 * scale:g} 0\n"
            "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n" + legs + spine + "}\n")
    row = " ".join(["0", f"{100 * scale:g}", "0"] + ["0"] * (3 + 3 * 16))
    return text + f"MOTION\nFrames: {n_frames}\nFrame Time: 0.0333333\n" + "\n".join([row] * n_frames) + "\n"


def test_a_bvh_in_inches_is_read_as_a_person_standing_on_the_floor(tmp_path):
    p = tmp_path / "inches.bvh"
    p.write_text(standing_bvh(1 / 2.54))
    m = read_motion(p)
    assert m.meta["units"] == "in" and m.meta["units_inferred"] is True
    np.testing.assert_allclose(m.points_world_m["pelvis"][0], [0.0, 0.0, 1.0], atol=1e-4)
    assert m.points_world_m["LF/toe"][0, 2] == pytest.approx(0.05, abs=1e-4)  # toe base: 100 - 45 - 45 - 5 - 5 cm
    tracks = detect_contacts(m)
    assert tracks.tracks["LF"].all() and tracks.tracks["RF"].all()
    explicit = read_motion(p, units="in")
    assert explicit.meta["units_inferred"] is False
    np.testing.assert_array_equal(explicit.points_world_m["LF"], m.points_world_m["LF"])


def test_the_root_offset_is_the_rest_position_not_added_to_the_position_channels(tmp_path):
    p = tmp_path / "cm.bvh"
    p.write_text(standing_bvh(1.0))
    m = read_motion(p)
    assert m.meta["units"] == "cm" and m.meta["position_channels"] == "absolute"
    assert m.points_world_m["pelvis"][0, 2] == pytest.approx(1.0)
    literal = read_motion(p, position_channels="relative")  # the Biovision reading floats the body 1 m up
    assert literal.points_world_m["pelvis"][0, 2] == pytest.approx(2.0)
    with pytest.raises(ConfigError, match="position_channels"):
        read_motion(p, position_channels="both")


# --------------------------------------------------------------------------------------------
# Planted hands
# --------------------------------------------------------------------------------------------


def hand_plant_motion(*, sweep: bool = False) -> Motion:
    """1.5 s at 100 Hz, feet and pelvis in the air: LH plants on the floor from 0.3 to 0.7 s and
    RH from 0.8 to 1.2 s, each hand centre turning 120 degrees about its fixed contact point
    (radius 8 cm, 0.42 m/s: faster than the hands' speed limits), arriving and leaving at 2 m/s.
    With ``sweep`` the hands instead glide 3 cm above the floor at 0.6 m/s (no plant)."""
    t = np.arange(150) / 100.0
    r = 0.08
    pts = {}
    for limb, (t0, t1), c in (("LH", (0.3, 0.7), np.array([0.0, 0.2, 0.0])), ("RH", (0.8, 1.2), np.array([0.6, -0.2, 0.0]))):
        u = np.clip((t - t0) / (t1 - t0), 0.0, 1.0)
        if sweep:
            p = c + np.stack([0.6 * (t - t0) * (u > 0) * (u < 1), np.zeros_like(t), np.full_like(t, 0.03)], axis=1)
        else:
            theta = np.radians(150.0 - 120.0 * u)
            p = c + r * np.stack([np.cos(theta), np.zeros_like(t), np.sin(theta)], axis=1)
        p[:, 2] += 2.0 * (np.maximum(t0 - t, 0.0) + np.maximum(t - t1, 0.0))
        pts[limb] = p
    air = np.stack([t, np.zeros_like(t), np.full_like(t, 1.2)], axis=1)
    pts.update(LF=air + [0, 0.1, 0], RF=air - [0, 0.1, 0], pelvis=air)
    R = np.broadcast_to(np.eye(3), (len(t), 3, 3))
    return Motion(times_s=t, points_world_m=pts, com_world_m=air, R_world_body=R, surfaces=(floor(0.0),))


def test_a_hand_turning_about_its_planted_contact_point_is_in_contact():
    m = hand_plant_motion()
    tracks = detect_contacts(m)
    for limb, (on_s, off_s) in (("LH", (0.3, 0.7)), ("RH", (0.8, 1.2))):
        (start, end), = tracks.intervals(limb)
        assert abs(m.times_s[start] - on_s) <= TOLERANCE_S and abs(m.times_s[end - 1] - off_s) <= TOLERANCE_S
        assert set(tracks.surface[limb][tracks.tracks[limb]]) == {"floor"}
    speed_only = ContactConfig.from_dict({"hands": {"planted_hold_s": 0.0}})
    assert not any(detect_contacts(m, speed_only).tracks[limb].any() for limb in ("LH", "RH"))


def test_a_hand_gliding_low_over_the_floor_is_not_planted():
    tracks = detect_contacts(hand_plant_motion(sweep=True))
    assert not tracks.tracks["LH"].any() and not tracks.tracks["RH"].any()


@pytest.mark.parametrize("clip", ["humanoid3d_crawl.txt", "humanoid3d_getup_facedown.txt"])
def test_the_deepmimic_crawl_and_get_up_show_both_hands_on_the_floor(clip):
    m = read_motion(shared_path("data", "real", "deepmimic", clip))
    tracks = detect_contacts(normalise_motion(m))
    for limb in ("LH", "RH"):
        runs = [(s, e) for s, e in tracks.intervals(limb) if m.times_s[e - 1] - m.times_s[s] >= 0.1]
        assert runs, f"{clip}: {limb} has no floor contact of 0.1 s"
        assert set(tracks.surface[limb][tracks.tracks[limb]]) == {"floor"}
    assert set(LIMBS) == set(tracks.tracks)
