"""The BVH reader on small files written here (there is no BVH file in ../shared)."""

from __future__ import annotations

import pathlib
import tempfile

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from motionlm.errors import ConfigError, MotionFormatError
from motionlm.motion import read_motion
from motionlm.motion.readers.bvh import bvh_forward_kinematics, read_bvh, read_bvh_data

TWO_BONE = """HIERARCHY
ROOT A
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT B
  {
    OFFSET 0 10 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 10 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.5
1 2 3 90 0 0 90 0 0
0 0 0 0 0 0 0 90 0
"""


def write(tmp_path, text: str, name: str = "clip.bvh"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_two_bone_chain_matches_hand_computed_forward_kinematics(tmp_path):
    data = read_bvh_data(write(tmp_path, TWO_BONE))
    assert [j.name for j in data.joints] == ["A", "B", "B_End"]
    pos, _ = bvh_forward_kinematics(data)  # file units (cm), y up
    # frame 0: A at (1,2,3) turned 90 deg about z, so its +y bone points to -x: B = (1-10, 2, 3);
    # B adds another 90 deg: its +y bone points to -y: end = (-9, 2-10, 3)
    np.testing.assert_allclose(pos[0], [[1, 2, 3], [-9, 2, 3], [-9, -8, 3]], atol=1e-9)
    # frame 1: B turns 90 deg about x: its +y bone points to +z
    np.testing.assert_allclose(pos[1], [[0, 0, 0], [0, 10, 0], [0, 10, 10]], atol=1e-9)


def test_rotation_channels_apply_in_the_order_the_file_lists_them(tmp_path):
    zx = TWO_BONE.replace("0 0 0 0 0 0 0 90 0", "0 0 0 0 0 0 90 90 0")
    xz = zx.replace("CHANNELS 3 Zrotation Xrotation Yrotation", "CHANNELS 3 Xrotation Zrotation Yrotation")
    end_zx = bvh_forward_kinematics(read_bvh_data(write(tmp_path, zx, "zx.bvh")))[0][1, 2]
    end_xz = bvh_forward_kinematics(read_bvh_data(write(tmp_path, xz, "xz.bvh")))[0][1, 2]
    # Rz(90) Rx(90) (0,10,0) = (0,0,10) + B; Rx(90) Rz(90) (0,10,0) = (-10,0,0) + B  (B = (0,10,0))
    np.testing.assert_allclose(end_zx, [0, 10, 10], atol=1e-9)
    np.testing.assert_allclose(end_xz, [-10, 10, 0], atol=1e-9)


def test_two_bone_chain_as_a_motion_in_metres_z_up_with_a_custom_mapping(tmp_path):
    mapping = {"pelvis": "A", "LF": "B", "RF": "B", "LH": "B_End", "RH": "B_End", "LF/tip": "B_End"}
    m = read_motion(write(tmp_path, TWO_BONE, "chain.txt"), mapping=mapping, units="cm")
    np.testing.assert_allclose(m.times_s, [0.0, 0.5])
    # x_w = x, y_w = -z, z_w = y, in metres
    np.testing.assert_allclose(m.points_world_m["LF"][0], [-0.09, -0.03, 0.02], atol=1e-12)
    np.testing.assert_allclose(m.points_world_m["LF/tip"][0], [-0.09, -0.03, -0.08], atol=1e-12)
    np.testing.assert_allclose(m.points_world_m["joint/B_End"][1], [0.0, -0.10, 0.10], atol=1e-12)
    assert m.meta["format"] == "bvh" and m.meta["frame_rate_hz"] == 2.0


def full_body_bvh(n_frames: int = 4) -> str:
    """A small T-posed humanoid (y up, facing +z, cm) swinging its left arm about x."""
    def joint(name, off, children="", ch="CHANNELS 3 Zrotation Xrotation Yrotation"):
        return f"JOINT {name}\n{{\nOFFSET {off}\n{ch}\n{children}}}\n"

    end = "End Site\n{\nOFFSET 0 -5 0\n}\n"
    left_leg = joint("LeftUpLeg", "10 0 0", joint("LeftLeg", "0 -45 0", joint("LeftFoot", "0 -45 0", joint("LeftToeBase", "0 -5 12", end))))
    right_leg = joint("RightUpLeg", "-10 0 0", joint("RightLeg", "0 -45 0", joint("RightFoot", "0 -45 0", joint("RightToeBase", "0 -5 12", end))))
    left_arm = joint("LeftArm", "18 45 0", joint("LeftForeArm", "28 0 0", joint("LeftHand", "25 0 0", end)))
    right_arm = joint("RightArm", "-18 45 0", joint("RightForeArm", "-28 0 0", joint("RightHand", "-25 0 0", end)))
    spine = joint("Spine", "0 10 0", left_arm + right_arm + joint("Head", "0 55 0", end))
    root = ("HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
            + left_leg + right_leg + spine + "}\n")
    n_ch = 6 + 3 * 16  # 17 joints
    rows = []
    for t in range(n_frames):
        v = np.zeros(n_ch)
        v[1] = 100.0  # hips 1 m up
        v[2] = 10.0 * t  # walking along +z
        rows.append(" ".join(f"{x:g}" for x in v))
    return root + f"MOTION\nFrames: {n_frames}\nFrame Time: 0.0333333\n" + "\n".join(rows) + "\n"


def test_full_body_bvh_with_default_mapping(tmp_path):
    m = read_bvh(write(tmp_path, full_body_bvh()))
    assert m.meta["mapping"]["LF"] == "LeftFoot" and m.meta["mapping"]["pelvis"] == "Hips"
    assert "LF/toe" in m.points_world_m
    np.testing.assert_allclose(m.points_world_m["pelvis"][0], [0.0, 0.0, 1.0], atol=1e-12)
    assert m.points_world_m["LF"][0, 2] == pytest.approx(0.10)
    # facing +z in the file = -y in the world; the character's left (+x in the file) stays +x in
    # the world, and must come out as +y in the body frame
    np.testing.assert_allclose(m.R_world_body[0, :, 0], [0.0, -1.0, 0.0], atol=1e-12)
    e = m.end_effectors_body_m(0)
    assert e[1] > 0.05 and e[4] < -0.05 and e[7] > 0.5 and e[10] < -0.5
    assert m.skeleton is not None and len(m.skeleton.names) == 17 + 5  # joints + end sites
    assert 0.9 < m.com_world_m[0, 2] < 1.3


def test_facing_axis_option_overrides_the_hip_heading(tmp_path):
    m = read_bvh(write(tmp_path, full_body_bvh()), facing_axis="+x")
    np.testing.assert_allclose(m.R_world_body[0, :, 0], [1.0, 0.0, 0.0], atol=1e-12)
    with pytest.raises(ConfigError, match="facing_axis"):
        read_bvh(write(tmp_path, full_body_bvh()), facing_axis="forward")


def test_z_up_bvh_is_not_rotated(tmp_path):
    m = read_bvh(write(tmp_path, TWO_BONE), mapping={"pelvis": "A", "LF": "B", "RF": "B", "LH": "B_End", "RH": "B_End"},
                 up_axis="z", units="m")
    np.testing.assert_allclose(m.points_world_m["LF"][0], [-9.0, 2.0, 3.0], atol=1e-12)


def test_mapping_to_a_joint_that_does_not_exist_names_the_joints(tmp_path):
    with pytest.raises(MotionFormatError, match=r"mapping\['LH'\] = 'LeftPaw' is not a joint of this file.*LeftHand"):
        read_bvh(write(tmp_path, full_body_bvh()), mapping={"LH": "LeftPaw"})


def test_missing_required_points_ask_for_a_mapping(tmp_path):
    with pytest.raises(MotionFormatError, match=r"no joint for \['LF', 'RF', 'LH', 'RH', 'pelvis'\]; pass mapping="):
        read_bvh(write(tmp_path, TWO_BONE))

angle = st.floats(min_value=-180.0, max_value=180.0, allow_nan=False)


@settings(max_examples=40, deadline=None)
@given(st.lists(angle, min_size=6, max_size=6))
def test_vectorised_fk_equals_explicit_matrix_products(angles):
    """The batched FK equals the textbook per-frame product of homogeneous transforms."""
    text = TWO_BONE.replace("1 2 3 90 0 0 90 0 0", "1 2 3 " + " ".join(f"{a:.6f}" for a in angles))
    with tempfile.TemporaryDirectory() as tmp:
        p = pathlib.Path(tmp) / "c.bvh"
        p.write_text(text)
        pos, _ = bvh_forward_kinematics(read_bvh_data(p))

    def R(axis, deg):
        a = np.deg2rad(deg)
        c, s = np.cos(a), np.sin(a)
        return {"x": np.array([[1, 0, 0], [0, c, -s], [0, s, c]]),
                "y": np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]),
                "z": np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])}[axis]

    def H(rot, trans):
        h = np.eye(4)
        h[:3, :3], h[:3, 3] = rot, trans
        return h

    zr, xr, yr, zb, xb, yb = (float(f"{a:.6f}") for a in angles)  # the values as written to the file
    T_a = H(R("z", zr) @ R("x", xr) @ R("y", yr), [1, 2, 3])
    T_b = T_a @ H(R("z", zb) @ R("x", xb) @ R("y", yb), [0, 10, 0])
    end = T_b @ np.array([0, 10, 0, 1.0])
    np.testing.assert_allclose(pos[0, 1], T_b[:3, 3], atol=1e-9)
    np.testing.assert_allclose(pos[0, 2], end[:3], atol=1e-9)
