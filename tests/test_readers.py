"""The motion readers on the real recordings in ../shared/data/real (skipped where absent)."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from conftest import shared_path
from motionlm.errors import ConfigError
from motionlm.motion import Motion, read_motion
from motionlm.motion.readers import detect_format, plate_stance_intervals, read_body_model, read_mmm, read_trc
from motionlm.motion.readers.mmm_model import rpy_matrix

STANCE_SPEED_M_S = 0.25  # a foot moving slower than this is taken to be in stance


def real(*parts: str):
    return shared_path("data", "real", *parts)


@pytest.fixture(scope="module")
def walk395() -> Motion:
    return read_motion(real("kit-mmm", "walking_medium01_motion395.xml"))


@pytest.fixture(scope="module")
def wave() -> Motion:
    return read_motion(real("kit-mmm", "wave_left01.mmm2.xml"))


@pytest.fixture(scope="module")
def trc_walk() -> Motion:
    return read_motion(real("opensim", "rajagopal_walk.trc"), grf=real("opensim", "rajagopal_walk_grf.mot"))


def speed_m_s(m: Motion, name: str) -> np.ndarray:
    return np.linalg.norm(np.gradient(m.points_world_m[name], m.times_s, axis=0), axis=1)


def body_frames_are_rotations(m: Motion) -> None:
    R = m.R_world_body
    np.testing.assert_allclose(np.einsum("tji,tjk->tik", R, R), np.broadcast_to(np.eye(3), R.shape), atol=1e-9)
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-9)
    np.testing.assert_allclose(R[:, :, 2], np.broadcast_to([0.0, 0.0, 1.0], (m.n_frames, 3)), atol=1e-9)


# ----------------------------------------------------------------------------- format detection


@pytest.mark.parametrize(
    "parts, fmt",
    [
        (("kit-mmm", "walking_medium01_motion395.xml"), "mmm"),
        (("kit-mmm", "wave_left01.mmm2.xml"), "mmm"),
        (("opensim", "rajagopal_walk.trc"), "trc"),
        (("deepmimic", "humanoid3d_walk.txt"), "deepmimic"),
    ],
)
def test_reader_is_chosen_by_content_not_by_file_name(tmp_path, parts, fmt):
    renamed = tmp_path / "recording.dat"
    shutil.copy(real(*parts), renamed)
    assert detect_format(renamed) == fmt
    options = {"model": real("kit-mmm", "mmm_model_winter.xml")} if fmt == "mmm" else {}
    assert read_motion(renamed, **options).n_frames > 10


def test_read_motion_rejects_options_of_another_reader():
    with pytest.raises(ConfigError, match=r"does not take option\(s\) \['model'\]"):
        read_motion(real("opensim", "rajagopal_walk.trc"), model="mmm.xml")


# ----------------------------------------------------------------------------- TRC + MOT


def test_trc_is_converted_to_metres_and_z_up(trc_walk):
    m = trc_walk
    assert m.n_frames == 238 and m.frame_rate_hz == pytest.approx(100.0)
    # pelvis about 1 m above the floor, soles a few centimetres above it: metres, z up
    assert 0.9 < np.median(m.points_world_m["pelvis"][:, 2]) < 1.1
    assert 0.0 < np.median(m.points_world_m["LF"][:, 2]) < 0.12
    # the subject walks about 3 m along +x; y_w = -z_file puts the left foot on the +y side
    assert m.points_world_m["pelvis"][-1, 0] - m.points_world_m["pelvis"][0, 0] == pytest.approx(2.97, abs=0.1)
    assert np.all(m.points_world_m["LF/heel"][:, 1] > m.points_world_m["RF/heel"][:, 1])


def test_trc_body_frame_faces_the_walking_direction_and_left_is_left(trc_walk):
    m = trc_walk
    body_frames_are_rotations(m)
    assert np.all(m.R_world_body[:, 0, 0] > 0.9)  # forward = +x
    e = m.end_effectors_body_m()
    assert np.all(e[:, 7] > 0.1) and np.all(e[:, 10] < -0.1)  # LH on the left (+y body), RH on the right
    assert np.all(e[:, 2] < -0.7)  # feet far below the pelvis


def test_trc_contact_points_and_com(trc_walk):
    pts = trc_walk.points_world_m
    for limb in ("LF", "RF"):
        for extra in ("heel", "toe", "mt5"):
            assert f"{limb}/{extra}" in pts
    assert "LH/wrist" in pts and "marker/S2" in pts
    com = trc_walk.com_world_m
    assert 0.9 < np.median(com[:, 2]) < 1.1  # 55-60 % of a 1.8 m subject's height (an estimate)
    assert np.all(np.abs(com[:, 0] - pts["pelvis"][:, 0]) < 0.15)


def test_plate_stance_intervals_match_the_recorded_ground_truth():
    got = plate_stance_intervals(real("opensim", "rajagopal_walk_grf.mot"))
    want = {"RF": [(0.268, 1.024), (1.412, 2.168)], "LF": [(0.836, 1.590)]}
    assert sorted(got) == ["LF", "RF"]
    for limb in want:
        assert len(got[limb]) == len(want[limb])
        for (a, b), (wa, wb) in zip(got[limb], want[limb]):
            assert a == pytest.approx(wa, abs=1.5e-3) and b == pytest.approx(wb, abs=1.5e-3)


def test_force_plate_truth_is_resampled_to_the_trc_frames_and_marks_where_it_is_known(trc_walk):
    m = trc_walk
    truth, valid = m.contacts_truth, m.meta["contacts_truth_valid"]
    t = m.times_s
    assert set(truth) == {"LF", "RF"}
    assert np.array_equal(truth["RF"], ((t >= 0.268) & (t <= 1.0235)) | ((t >= 1.412) & (t <= 2.1675)))
    assert np.array_equal(truth["LF"], (t >= 0.8365) & (t <= 1.589))
    # the truth is known inside plate stances and between two plate stances of the same foot
    assert np.all(valid["RF"][truth["RF"]]) and np.all(valid["LF"][truth["LF"]])
    assert np.all(valid["RF"][(t > 1.05) & (t < 1.40)]) and not np.any(truth["RF"][(t > 1.05) & (t < 1.40)])
    # before the first plate stance nothing is known (the foot may be on the floor off the plates)
    assert not np.any(valid["RF"][t < 0.26]) and not np.any(valid["LF"][t < 0.83])
    assert not np.any(valid["LF"][t > 1.6])


def test_trc_soles_are_slow_and_low_while_the_plates_feel_them(trc_walk):
    m = trc_walk
    for limb in ("LF", "RF"):
        stance = m.contacts_truth[limb]
        assert np.median(speed_m_s(m, f"{limb}/heel")[stance]) < 0.3
        lowest = np.min([m.points_world_m[f"{limb}/{p}"][:, 2] for p in ("heel", "toe", "mt5")], axis=0)
        assert np.max(lowest[stance]) < 0.06  # some marker of the foot stays near the floor


# ----------------------------------------------------------------------------- MMM


def test_mmm_model_is_read_from_its_xml_in_chain_order():
    body = read_body_model(real("kit-mmm", "mmm_model_winter.xml"))
    order = [n.name for n in body.nodes]
    assert order.index("BPx_joint") < order.index("BPz_joint") < order.index("BPy_joint")  # x -> z -> y, not alphabetical
    assert sum(n.mass_fraction for n in body.nodes) == pytest.approx(1.0, abs=1e-6)
    for node in body.nodes:
        if node.parent >= 0:
            assert node.parent < body.index[node.name]  # parents come first


def test_mmm_model_rest_pose_faces_plus_y_with_its_left_at_minus_x():
    body = read_body_model(real("kit-mmm", "mmm_model_winter.xml"))
    T0 = np.eye(4)[None]
    poses = body.forward_kinematics(T0, {}, scale=1.8)
    p = {n.name: poses[0, i, :3, 3] for i, n in enumerate(body.nodes)}
    assert p["Hand L TCP"][0] < -0.1 < 0.1 < p["Hand R TCP"][0]
    assert p["LFx_joint"][1] > p["LeftFootHeight_joint"][1]  # toes ahead (+y) of the sole point
    leg = p["root_joint"][2] - p["LeftFootHeight_joint"][2]
    assert 0.8 < leg < 1.0  # a 1.8 m subject's pelvis-to-sole height


def test_mmm_forward_kinematics_of_a_batch_equals_frame_by_frame():
    body = read_body_model(real("kit-mmm", "mmm_model_winter.xml"))
    rng = np.random.default_rng(0)
    T = 5
    Troot = np.tile(np.eye(4), (T, 1, 1))
    Troot[:, :3, :3] = rpy_matrix(*rng.uniform(-0.5, 0.5, (3, T)))
    Troot[:, :3, 3] = rng.normal(size=(T, 3))
    q = {n: rng.uniform(-0.5, 0.5, T) for n in body.revolute_names}
    batch = body.forward_kinematics(Troot, q, scale=1.7)
    for t in range(T):
        single = body.forward_kinematics(Troot[t:t + 1], {n: v[t:t + 1] for n, v in q.items()}, scale=1.7)
        np.testing.assert_allclose(batch[t], single[0], atol=1e-12)


def test_rpy_is_rz_ry_rx():
    r, p, y = 0.3, -0.2, 1.1
    Rx = np.array([[1, 0, 0], [0, np.cos(r), -np.sin(r)], [0, np.sin(r), np.cos(r)]])
    Ry = np.array([[np.cos(p), 0, np.sin(p)], [0, 1, 0], [-np.sin(p), 0, np.cos(p)]])
    Rz = np.array([[np.cos(y), -np.sin(y), 0], [np.sin(y), np.cos(y), 0], [0, 0, 1]])
    np.testing.assert_allclose(rpy_matrix(np.array(r), np.array(p), np.array(y)), Rz @ Ry @ Rx, atol=1e-12)


def test_motion_395_soles_stay_within_30_mm_of_the_floor_during_stance(walk395):
    m = walk395
    assert m.meta["format"] == "mmm-legacy" and m.n_frames == 318
    for limb in ("LF", "RF"):
        stance = speed_m_s(m, limb) < STANCE_SPEED_M_S
        assert stance.sum() > 60, limb
        z = m.points_world_m[limb][stance, 2]
        assert np.all(np.abs(z) <= 0.030), (limb, z.min(), z.max())


def test_motion_395_wrists_between_075_and_095_m(walk395):
    for limb in ("LH", "RH"):
        z = walk395.points_world_m[f"{limb}/wrist"][:, 2]
        assert 0.75 <= z.min() and z.max() <= 0.95, (limb, z.min(), z.max())


def test_motion_395_com_advances_about_2_4_m(walk395):
    com = walk395.com_world_m
    advance = np.linalg.norm(com[-1, :2] - com[0, :2])
    assert 2.2 < advance < 2.7
    assert 0.9 < np.median(com[:, 2]) < 1.05  # 55 % of 1.8 m


def test_motion_395_body_frame_points_along_the_walk(walk395):
    m = walk395
    body_frames_are_rotations(m)
    walk_dir = m.com_world_m[-1, :2] - m.com_world_m[0, :2]
    walk_dir /= np.linalg.norm(walk_dir)
    assert np.all(m.R_world_body[:, :2, 0] @ walk_dir > 0.9)
    e = m.end_effectors_body_m()
    assert np.all(e[:, 7] > 0.1) and np.all(e[:, 10] < -0.1)  # left hand on the left


def test_motion_395_has_skeleton_and_points(walk395):
    m = walk395
    assert m.skeleton is not None and "HeadSegment_joint" in m.skeleton.names
    assert m.meta["subject_height_m"] == pytest.approx(1.8)
    assert {"LF/toe", "RF/toe", "LH/wrist", "RH/wrist"} <= set(m.points_world_m)
    head = m.skeleton.p_world_m[:, m.skeleton.names.index("HeadSegment_joint"), 2]
    assert 1.5 < np.median(head) < 1.8


def test_wave_mmm2_keeps_both_feet_on_the_floor_and_raises_the_left_hand(wave):
    m = wave
    assert m.meta["format"] == "mmm2" and m.n_frames == 427
    for limb in ("LF", "RF"):
        p = m.points_world_m[limb]
        assert np.all(np.abs(p[:, 2]) <= 0.030)
        assert np.ptp(p[:, 0]) < 0.03 and np.ptp(p[:, 1]) < 0.03
    assert m.points_world_m["LH"][:, 2].max() > 1.6 > m.points_world_m["RH"][:, 2].max()


def test_mmm_height_option_scales_the_body(tmp_path):
    m = read_mmm(real("kit-mmm", "wave_left01.mmm2.xml"), subject_height_m=1.6)
    leg = np.median(m.points_world_m["pelvis"][:, 2] - m.points_world_m["LF"][:, 2])
    assert 0.7 < leg < 0.85


# ----------------------------------------------------------------------------- DeepMimic


@pytest.mark.parametrize("clip, rate", [("walk", 30.0), ("crawl", 60.0), ("getup_facedown", 60.0)])
def test_deepmimic_clips_read_with_z_up(clip, rate):
    m = read_motion(real("deepmimic", f"humanoid3d_{clip}.txt"))
    assert m.frame_rate_hz == pytest.approx(rate, rel=1e-3)
    body_frames_are_rotations(m)
    assert m.points_world_m["LF"][:, 2].min() > -0.05


def test_deepmimic_walk_is_upright_with_left_on_the_left():
    m = read_motion(real("deepmimic", "humanoid3d_walk.txt"))
    assert 0.8 < m.points_world_m["pelvis"][:, 2].min()
    assert m.points_world_m["LF"][:, 2].min() < 0.03  # the soles reach the floor
    e = m.end_effectors_body_m()
    assert np.mean(e[:, 1]) > 0.03 and np.mean(e[:, 4]) < -0.03
    assert np.all(e[:, 7] > 0.1) and np.all(e[:, 10] < -0.1)


def test_deepmimic_crawl_puts_the_hands_near_the_floor_in_parts_of_the_clip():
    m = read_motion(real("deepmimic", "humanoid3d_crawl.txt"))
    for limb in ("LH", "RH"):
        near = m.points_world_m[limb][:, 2] < 0.12  # wrist centre within 8 cm of hand-sphere contact
        assert 0.1 < near.mean() < 0.9, limb
    assert m.points_world_m["pelvis"][:, 2].max() < 0.5
    # the knees carry the legs: LF/knee is a contact point of the leg
    assert m.points_world_m["LF/knee"][:, 2].min() < 0.06
    # crawling forward along the body's x axis
    e = m.end_effectors_body_m()
    assert np.mean(e[:, 6]) > 0.3 and np.mean(e[:, 0]) < -0.3


# ----------------------------------------------------------------------------- data configs


@pytest.mark.parametrize("name, n_motions", [("kit_mmm", 2), ("opensim", 1), ("deepmimic", 3)])
def test_data_configs_name_readable_motions(name, n_motions):
    from conftest import compose_app
    from motionlm.motion.readers import read_motions

    real()  # skip without ../shared
    data = compose_app("prepare", [f"data={name}"])["data"]  # typed (RecordedData), ${paths.shared_dir} resolved
    assert data["source"] == name
    motions = read_motions(data["motions"], data["options"])
    assert len(motions) == n_motions and all(isinstance(m, Motion) for m in motions)
    if name == "opensim":
        assert motions[0].contacts_truth is not None


def test_read_motions_rejects_a_spec_without_a_path():
    from motionlm.motion.readers import read_motions

    with pytest.raises(ConfigError, match="lacks 'path'"):
        read_motions([{"options": {}}])


def test_trc_markers_with_gaps_that_no_point_needs_are_dropped(tmp_path):
    lines = real("opensim", "rajagopal_walk.trc").read_text().splitlines()
    names = lines[3].split("\t")
    col = names.index("R.TH1")
    f = lines[40].split("\t")
    f[col:col + 3] = ["", "", ""]
    lines[40] = "\t".join(f)
    p = tmp_path / "gap.trc"
    p.write_text("\n".join(lines) + "\n")
    m = read_trc(p)
    assert "marker/R.TH1" not in m.points_world_m and "marker/R.TH2" in m.points_world_m
