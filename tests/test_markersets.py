"""Marker sets are recognised by their names (no marker map needed), prefixes are stripped, a
lower-body set reads without hands, and a file that fills no set gets an error naming every
missing marker with the closest names in the file."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import shared_path
from motionlm.errors import MotionFormatError
from motionlm.motion import read_motion
from motionlm.motion.readers.markersets import MARKER_SETS, MARKER_SET_NAMES, ROLES, identify_marker_set, normalise
from motionlm.motion.readers.trc import read_trc_data
from motionlm.prepare import SegmentationSettings, segment_and_sample
from motionlm.segmentation.contacts import detect_contacts

SRC = ("opensim", "rajagopal_walk.trc")
COMPARED = ("LF", "RF", "LH", "RH", "pelvis", "LF/heel", "RF/toe")


def real(*parts):
    return shared_path("data", "real", *parts)


def write_trc(path, names, xyz_m, rate_hz):
    """A TRC file (mm, the file's own axes) of marker trajectories xyz_m (T, N, 3) in metres."""
    T, N, _ = xyz_m.shape
    head = ["PathFileType\t4\t(X/Y/Z)\tx.trc", "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits",
            f"{rate_hz}\t{rate_hz}\t{T}\t{N}\tmm", "Frame#\tTime\t" + "\t\t\t".join(names) + "\t\t",
            "\t\t" + "\t".join(f"{a}{k + 1}" for k in range(N) for a in "XYZ")]
    rows = [f"{t + 1}\t{t / rate_hz:.6f}\t" + "\t".join(f"{v:.6f}" for v in xyz_m[t].reshape(-1) * 1000.0) for t in range(T)]
    path.write_text("\n".join(head + [""] + rows) + "\n")
    return path


def raw_roles():
    """The real file's raw marker arrays (file axes, metres) and its role -> marker name."""
    data = read_trc_data(real(*SRC), up_axis="z")
    return data, identify_marker_set(list(data.markers_world_m))


def synthesise(mset, data, roles, prefix=""):
    """The real recording with only its role markers, renamed to ``mset``'s first candidate per
    role ("A+B": two markers 1 cm either side of the real one; a shared name such as V.Sacral: the
    midpoint of the roles it stands for)."""
    out: dict[str, list] = {}
    for role in ROLES:
        cands = mset.roles.get(role)
        if not cands or role not in roles.roles:
            continue
        real_xyz = data.markers_world_m[roles.roles[role][0]]
        pick = next((c for c in cands if not c[0].upper() in "LR"), cands[0])
        if "+" in pick:
            a, b = pick.split("+")
            out[a] = [real_xyz + [0.01, 0, 0]]
            out[b] = [real_xyz - [0.01, 0, 0]]
        else:
            out.setdefault(pick, []).append(real_xyz)
    names = list(out)
    xyz = np.stack([np.mean(out[n], axis=0) for n in names], axis=1)
    return [prefix + n for n in names], xyz


@pytest.mark.parametrize("mset", MARKER_SETS, ids=MARKER_SET_NAMES)
def test_each_marker_set_is_recognised_and_gives_the_real_files_points(tmp_path, mset):
    data, roles = raw_roles()
    names, xyz = synthesise(mset, data, roles)
    m = read_motion(write_trc(tmp_path / f"{mset.name}.trc", names, xyz, data.frame_rate_hz))
    ref = read_motion(real(*SRC))
    assert m.meta["marker_set"] == mset.name
    assert m.meta["hands_tracked"] is mset.hands
    for p in COMPARED if mset.hands else ("LF", "RF", "pelvis"):
        np.testing.assert_allclose(m.points_world_m[p], ref.points_world_m[p], atol=2e-6)
    if mset.hands:
        np.testing.assert_allclose(m.com_world_m, ref.com_world_m, atol=2e-6)


def test_a_subject_prefix_is_stripped_and_the_names_kept(tmp_path):
    data, roles = raw_roles()
    cmu = next(s for s in MARKER_SETS if s.name == "cmu")
    names, xyz = synthesise(cmu, data, roles, prefix="Subject07:")
    m = read_motion(write_trc(tmp_path / "cmu.trc", names, xyz, data.frame_rate_hz))
    assert m.meta["marker_set"] == "cmu"
    assert m.meta["marker_roles"]["L.ASIS"] == "Subject07:LFWT"
    assert "marker/Subject07:LFWT" in m.points_world_m
    assert normalise("Sub 01:l_hee") == "LHEE"


def test_two_subjects_in_one_file_make_the_roles_ambiguous(tmp_path):
    data, roles = raw_roles()
    pig = next(s for s in MARKER_SETS if s.name == "vicon-plug-in-gait")
    a, xyz = synthesise(pig, data, roles, prefix="A:")
    b, _ = synthesise(pig, data, roles, prefix="B:")
    p = write_trc(tmp_path / "two.trc", a + b, np.concatenate([xyz, xyz + 2.0], axis=1), data.frame_rate_hz)
    with pytest.raises(MotionFormatError, match=r"ambiguous: A:LHEE, B:LHEE"):
        read_motion(p)
    m = read_motion(p, markers={r: f"B:{c[0]}" for r, c in pig.roles.items() if "+" not in c[0]} | {
        "L.Wrist": "B:LWRA", "R.Wrist": "B:RWRA"})
    assert m.meta["marker_roles"]["L.Heel"] == "B:LHEE"


def test_a_lower_body_set_reads_without_hands_and_never_finds_a_hand_contact(tmp_path):
    data, roles = raw_roles()
    g2354 = next(s for s in MARKER_SETS if s.name == "opensim-gait2354")
    names, xyz = synthesise(g2354, data, roles)
    p = write_trc(tmp_path / "legs.trc", names, xyz, data.frame_rate_hz)
    m = read_motion(p)
    assert m.meta["hands_tracked"] is False and m.meta["untracked_limbs"] == ("LH", "RH")
    assert "LH/wrist" not in m.points_world_m and np.all(np.isfinite(m.com_world_m))
    ref = read_motion(real(*SRC))
    # the stand-in hands hang 0.2 m beside the pelvis, at its height
    np.testing.assert_allclose(np.linalg.norm(m.points_world_m["LH"] - m.points_world_m["pelvis"], axis=1), 0.2)
    tracks = detect_contacts(m)
    assert not tracks.tracks["LH"].any() and not tracks.tracks["RH"].any()
    for foot in ("LF", "RF"):
        assert np.array_equal(tracks.tracks[foot], detect_contacts(ref).tracks[foot])
    _, seg = segment_and_sample(m, SegmentationSettings())
    assert len(seg.intervals) > 0
    # the full-body file read with hands_tracked=False behaves the same; True asks for the wrists
    assert read_motion(real(*SRC), hands_tracked=False).meta["untracked_limbs"] == ("LH", "RH")
    with pytest.raises(MotionFormatError, match=r"L\.Wrist \(looked for"):
        read_motion(p, hands_tracked=True)


def test_missing_markers_are_all_named_with_the_closest_names_and_the_sets_considered(tmp_path):
    data, _ = raw_roles()
    names = list(data.markers_world_m)
    keep = [n for n in names if n not in ("L.Heel", "R.Toe")]
    renamed = ["LeftWristMk" if n == "L.Wrist" else n for n in keep]
    xyz = np.stack([data.markers_world_m[n] for n in keep], axis=1)
    p = write_trc(tmp_path / "odd.trc", renamed, xyz, data.frame_rate_hz)
    with pytest.raises(MotionFormatError) as info:
        read_motion(p)
    msg = str(info.value)
    assert msg.count(str(p)) == 1, msg
    for role in ("L.Heel", "R.Toe", "L.Wrist"):
        assert f"{role} (looked for" in msg
    assert "closest in the file: LeftWristMk" in msg
    assert "closest in the file: R.Heel" in msg  # L.Heel's nearest neighbour
    assert all(name in msg for name in MARKER_SET_NAMES)
    assert "pass markers={role: name}" in msg and "and 19 more" in msg
    m = read_motion(p, markers={"L.Heel": "L.Ankle", "R.Toe": "R.MT5", "L.Wrist": "LeftWristMk"})
    assert m.meta["marker_roles"]["L.Wrist"] == "LeftWristMk"
