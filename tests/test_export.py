"""motionlm.motion.export: TRC + JSON sidecar + index.csv per motion, read back exactly by the TRC reader."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from conftest import shared_path
from motionlm.errors import ConfigError
from motionlm.motion import LIMBS, Motion, Skeleton, Surface, floor, read_motion
from motionlm.motion.export import (
    INDEX_COLUMNS,
    ExportError,
    contact_intervals_s,
    export_motions,
    motion_id_for,
    read_index,
    trc_markers,
    write_motion_json,
    write_trc,
)
from motionlm.motion.readers.trc import EXPORT_MARKERS, read_trc, read_trc_data

TOL_M = 1e-6
TOL_S = 1e-6
JSON_KEYS = {"motion_id", "task", "direction", "surfaces", "contacts"}
SURFACE_KEYS = {"name", "kind", "shape", "height_m", "center_m", "half_extent_m", "p0_m", "p1_m", "radius_m"}
SYNTHETIC_JOINTS = ("pelvis", "hip_L", "knee_L", "ankle_L", "toe_L", "hip_R", "knee_R", "ankle_R", "toe_R", "neck", "head",
                    "shoulder_L", "elbow_L", "wrist_L", "hand_L", "shoulder_R", "elbow_R", "wrist_R", "hand_R")


@pytest.fixture(scope="module")
def synthetic_two() -> list[Motion]:
    from motionlm.motion.synthetic import SyntheticConfig, generate_motions

    ms = list(generate_motions(SyntheticConfig(trials_per_task=1), seed=0))
    return ms[:2]


@pytest.fixture(scope="module")
def exported(synthetic_two, tmp_path_factory):
    out = tmp_path_factory.mktemp("export") / "motions"
    items = [(m, contact_intervals_s(m.times_s, m.contacts_truth)) for m in synthetic_two]
    return out, export_motions(items, out)


def tiny_motion(*, T: int = 6, joints=("pelvis", "knee"), meta=None, com=None, joint_values=None) -> Motion:
    """A hand-made motion (no generator needed): points on a line, one skeleton."""
    t = np.arange(T) * 0.01
    base = np.stack([t, 0.1 * t, np.full(T, 0.9)], axis=1)
    pts = {name: base + 0.1 * k for k, name in enumerate(("LF", "RF", "LH", "RH", "pelvis"))}
    p = np.stack([base + 0.01 * j for j in range(len(joints))], axis=1) if joint_values is None else joint_values
    if "pelvis" in joints:
        p[:, joints.index("pelvis")] = pts["pelvis"]
    R = np.broadcast_to(np.eye(3), (T, 3, 3))
    return Motion(times_s=t, points_world_m=pts, com_world_m=base + 0.05 if com is None else com, R_world_body=R,
                  surfaces=(floor(),), skeleton=Skeleton(names=tuple(joints), parents=(-1,) + (0,) * (len(joints) - 1), p_world_m=p),
                  meta={"source": "hand/tiny.xml"} if meta is None else meta)


NO_CONTACTS = {limb: [] for limb in LIMBS}


# ----------------------------------------------------------------------------- round trip


def test_synthetic_export_reads_back_within_a_micrometre(synthetic_two, exported):
    out, index = exported
    for m, mid in zip(synthetic_two, index["motion_id"]):
        r = read_motion(out / f"{mid}.trc")  # no options: the export is recognised and read z up
        assert r.meta["layout"] == "motionlm-export" and r.meta["up_axis_in_file"] == "z"
        assert r.n_frames == m.n_frames
        np.testing.assert_allclose(r.times_s, m.times_s, atol=TOL_S, rtol=0)
        assert r.meta["frame_rate_hz"] == pytest.approx(m.meta["frame_rate_hz"], abs=1e-6)
        assert r.frame_rate_hz == pytest.approx(m.frame_rate_hz, rel=1e-6)
        for name in ("LF", "RF", "LH", "RH", "pelvis"):
            np.testing.assert_allclose(r.points_world_m[name], m.points_world_m[name], atol=TOL_M, rtol=0, err_msg=name)
        np.testing.assert_allclose(r.com_world_m, m.com_world_m, atol=TOL_M, rtol=0)
        assert r.skeleton.names == m.skeleton.names == SYNTHETIC_JOINTS
        np.testing.assert_allclose(r.skeleton.p_world_m, m.skeleton.p_world_m, atol=TOL_M, rtol=0)
        # every marker in the file, as the exporter defines them
        for name, arr in trc_markers(m).items():
            got = r.com_world_m if name == "com" else r.points_world_m[name] if name in LIMBS else \
                r.skeleton.p_world_m[:, r.skeleton.names.index(name)]
            np.testing.assert_allclose(got, arr, atol=TOL_M, rtol=0, err_msg=name)
        # the body frame is rebuilt (hip_L - hip_R heading): a rotation with z up
        R = r.R_world_body
        np.testing.assert_allclose(np.einsum("tji,tjk->tik", R, R), np.broadcast_to(np.eye(3), R.shape), atol=1e-9)
        np.testing.assert_allclose(R[:, :, 2], np.broadcast_to([0.0, 0.0, 1.0], (r.n_frames, 3)), atol=1e-9)


def test_read_back_skeleton_parents_follow_the_synthetic_hierarchy(synthetic_two, exported):
    from motionlm.motion import synthetic

    out, index = exported
    r = read_motion(out / f"{index['motion_id'][0]}.trc")
    parents = getattr(synthetic, "SKELETON_PARENTS", None)
    if parents is None:  # the generator no longer publishes it: the reader falls back to a star
        assert r.skeleton.parents == (-1,) + (0,) * (len(r.skeleton.names) - 1)
    else:
        assert r.skeleton.parents == tuple(parents) == synthetic_two[0].skeleton.parents


def test_trc_header_follows_opensim(exported):
    out, index = exported
    mid = index["motion_id"][0]
    lines = (out / f"{mid}.trc").read_text(encoding="utf-8").split("\n")
    assert lines[0] == f"PathFileType\t4\t(X/Y/Z)\t{mid}.trc"
    assert lines[1] == "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames"
    values = dict(zip(lines[1].split("\t"), lines[2].split("\t")))
    markers = list(SYNTHETIC_JOINTS) + ["LF", "RF", "LH", "RH", "com"]
    assert values["Units"] == "m" and float(values["DataRate"]) == pytest.approx(100.0)
    assert int(values["NumMarkers"]) == len(markers) and values["OrigDataStartFrame"] == "1"
    assert lines[3] == "Frame#\tTime\t" + "".join(f"{n}\t\t\t" for n in markers)
    assert lines[4].startswith("\t\tX1\tY1\tZ1\tX2\tY2\tZ2\t")
    first = lines[6].split("\t")
    assert first[0] == "1" and first[1] == "0.000000" and len(first) == 2 + 3 * len(markers)
    assert lines[7].split("\t")[0] == "2"
    assert len([ln for ln in lines[5:] if ln]) == int(values["NumFrames"])


def test_up_axis_can_be_forced(exported):
    out, index = exported
    path = out / f"{index['motion_id'][0]}.trc"
    z = read_trc_data(path, up_axis="z")
    as_y = read_trc_data(path)  # the raw parser's default stays y up (OpenSim files)
    auto = read_trc_data(path, up_axis="auto")
    assert (z.up_axis, as_y.up_axis, auto.up_axis) == ("z", "y", "z")
    p = z.markers_world_m["pelvis"]
    np.testing.assert_array_equal(auto.markers_world_m["pelvis"], p)
    np.testing.assert_array_equal(as_y.markers_world_m["pelvis"], np.stack([p[:, 0], -p[:, 2], p[:, 1]], axis=1))
    assert read_trc(path, up_axis="y").meta["up_axis_in_file"] == "y"
    with pytest.raises(ConfigError, match="up_axis must be one of"):
        read_trc_data(path, up_axis="x")


def test_index_has_exactly_the_contract_columns(synthetic_two, exported):
    out, index = exported
    text = (out / "index.csv").read_text(encoding="utf-8")
    assert text.split("\n")[0] == "motion_id,task,direction,trc,frame_rate_hz,subject_height_m"
    frame = read_index(out)
    assert tuple(frame.columns) == INDEX_COLUMNS and len(frame) == len(synthetic_two)
    assert list(frame["motion_id"]) == list(index["motion_id"]) == ["walk_00", "handrail_00"]
    for m, row in zip(synthetic_two, frame.itertuples()):
        assert (row.task, row.direction, row.trc) == (m.meta["task"], m.meta["direction"], f"{row.motion_id}.trc")
        assert (out / row.trc).is_file()
        assert row.frame_rate_hz == pytest.approx(100.0) and row.subject_height_m == pytest.approx(m.meta["subject_height_m"])


def test_json_sidecar_has_the_contract_keys(synthetic_two, exported):
    out, index = exported
    for m, mid in zip(synthetic_two, index["motion_id"]):
        rec = json.loads((out / f"{mid}.json").read_text(encoding="utf-8"))
        assert JSON_KEYS <= set(rec)
        assert (rec["motion_id"], rec["task"], rec["direction"]) == (mid, m.meta["task"], m.meta["direction"])
        assert all(set(s) == SURFACE_KEYS for s in rec["surfaces"])
        assert [Surface.from_dict(s).to_dict() for s in rec["surfaces"]] == [s.to_dict() for s in m.surfaces]
        assert set(rec["contacts"]) == set(LIMBS)
        assert rec["contacts"] == contact_intervals_s(m.times_s, m.contacts_truth)
        assert rec["trc"] == f"{mid}.trc" and rec["up_axis"] == "z" and rec["units"] == "m"


def test_contact_intervals_are_first_and_last_frame_times():
    t = np.array([0.0, 0.1, 0.2, 0.3, 0.4, 0.5])
    tracks = {"LF": [True, True, False, False, True, True], "RF": [False, False, True, False, False, False],
              "LH": [False] * 6, "RH": [True] * 6}
    assert contact_intervals_s(t, tracks) == {"LF": [[0.0, 0.1], [0.4, 0.5]], "RF": [[0.2, 0.2]], "LH": [], "RH": [[0.0, 0.5]]}
    with pytest.raises(ValueError, match="track 'LF' has shape"):
        contact_intervals_s(t, {"LF": [True, False]})


def test_trc_data_reader_package_parses_the_export(exported):
    """An independent TRC parser (PyPI trc-data-reader, module ``trc``) reads the file: skipped if absent."""
    trc = pytest.importorskip("trc", reason="trc-data-reader is not installed (pip install trc-data-reader)")
    if not hasattr(trc, "TRCData"):
        pytest.skip("the installed 'trc' module is not trc-data-reader's")
    out, index = exported
    path = out / f"{index['motion_id'][0]}.trc"
    data = trc.TRCData()
    data.load(str(path))
    ours = read_trc_data(path, up_axis="z")
    assert data["Markers"] == list(ours.markers_world_m) and data["Units"] == "m"
    assert data["NumFrames"] == len(ours.times_s) and data["DataRate"] == pytest.approx(100.0)
    np.testing.assert_allclose(data["Time"], ours.times_s, atol=TOL_S)
    for name in EXPORT_MARKERS:
        np.testing.assert_allclose(np.asarray(data[name]), ours.markers_world_m[name], atol=TOL_M, rtol=0)


# ----------------------------------------------------------------------------- real data


def test_kit_motion_exports_and_reads_back(tmp_path):
    m = read_motion(shared_path("data", "real", "kit-mmm", "walking_medium01_motion395.xml"))
    out = tmp_path / "motions"
    index = export_motions([(m, NO_CONTACTS)], out)
    assert list(index["motion_id"]) == ["walking_medium01_motion395"]
    row = pd.read_csv(out / "index.csv").iloc[0]
    assert pd.isna(row["task"]) and pd.isna(row["direction"]) and row["subject_height_m"] == pytest.approx(m.meta["subject_height_m"])
    path = out / "walking_medium01_motion395.trc"
    names = list(read_trc_data(path, up_axis="z").markers_world_m)
    assert not set(SYNTHETIC_JOINTS[1:]) & set(names), "joints KIT lacks must not be in its TRC"
    assert names[0] == "pelvis" and names[-5:] == ["LF", "RF", "LH", "RH", "com"]
    assert "root_joint" in names and "Hand_L_TCP" in names  # its own joints, whitespace as '_'
    r = read_motion(path)
    for name in ("LF", "RF", "LH", "RH", "pelvis"):
        np.testing.assert_allclose(r.points_world_m[name], m.points_world_m[name], atol=TOL_M, rtol=0, err_msg=name)
    np.testing.assert_allclose(r.com_world_m, m.com_world_m, atol=TOL_M, rtol=0)
    np.testing.assert_allclose(r.times_s, m.times_s, atol=TOL_S, rtol=0)
    j = m.skeleton.names.index("Hand L TCP")
    np.testing.assert_allclose(r.skeleton.p_world_m[:, r.skeleton.names.index("Hand_L_TCP")], m.skeleton.p_world_m[:, j], atol=TOL_M)
    assert r.skeleton.parents[r.skeleton.names.index("root_joint")] == r.skeleton.names.index("pelvis")  # a star


def test_opensim_trc_with_grf_exports_and_reads_back(tmp_path):
    grf = shared_path("data", "real", "opensim", "rajagopal_walk_grf.mot")
    m = read_motion(shared_path("data", "real", "opensim", "rajagopal_walk.trc"), grf=grf)
    contacts = {**NO_CONTACTS, **contact_intervals_s(m.times_s, m.contacts_truth)}
    index = export_motions([(m, contacts)], tmp_path)
    path = tmp_path / index["trc"][0]
    r = read_motion(path, grf=grf)
    for name in ("LF", "RF", "LH", "RH", "pelvis"):
        np.testing.assert_allclose(r.points_world_m[name], m.points_world_m[name], atol=TOL_M, rtol=0, err_msg=name)
    for limb, track in m.contacts_truth.items():
        np.testing.assert_array_equal(r.contacts_truth[limb], track)
    rec = json.loads((tmp_path / f"{index['motion_id'][0]}.json").read_text(encoding="utf-8"))
    assert rec["contacts"]["LF"] == contacts["LF"] and rec["subject_height_m"] is None
    assert pd.read_csv(tmp_path / "index.csv")["subject_height_m"].isna().all()


# ----------------------------------------------------------------------------- bad input


def test_colliding_ids_are_deduplicated(tmp_path):
    a = tiny_motion(meta={"task": "walk", "trial": 0})
    b = tiny_motion(meta={"task": "walk", "trial": 0})
    c = tiny_motion(meta={"motion_id": "WALK_00"})  # one file with walk_00 on a case-insensitive file system
    index = export_motions([(a, NO_CONTACTS), (b, NO_CONTACTS), (c, NO_CONTACTS)], tmp_path)
    assert list(index["motion_id"]) == ["walk_00", "walk_00_2", "WALK_00_3"]
    for mid in index["motion_id"]:
        assert (tmp_path / f"{mid}.trc").is_file() and (tmp_path / f"{mid}.json").is_file()
        assert json.loads((tmp_path / f"{mid}.json").read_text())["motion_id"] == mid


def test_motion_ids_are_file_name_safe():
    assert motion_id_for(tiny_motion(meta={"source": "/data/my take (1).bvh"}), 0) == "my_take_1"
    assert motion_id_for(tiny_motion(meta={"task": "beam table", "trial": 3}), 0) == "beam_table_03"
    assert motion_id_for(tiny_motion(meta={}), 7) == "motion_007"
    assert motion_id_for(tiny_motion(meta={"source": "../.."}), 2) == "motion_002"


def test_non_finite_coordinate_names_the_motion_and_marker(tmp_path):
    com = np.zeros((6, 3))
    com[3, 2] = np.nan  # Motion checks points_world_m for NaN, not com_world_m
    m = tiny_motion(com=com, meta={"task": "walk", "trial": 1})
    with pytest.raises(ExportError, match=r"motion 'walk_01': marker 'com' has a non-finite z .* at frame 3"):
        export_motions([(m, NO_CONTACTS)], tmp_path)
    assert not (tmp_path / "walk_01.trc").exists() and not (tmp_path / "index.csv").exists()
    joints = np.zeros((6, 2, 3))
    joints[0, 1, 0] = np.inf
    with pytest.raises(ExportError, match=r"marker 'knee' has a non-finite x"):
        write_trc(tiny_motion(joint_values=joints), tmp_path / "x.trc")


def test_joint_named_like_a_fixed_marker_is_left_out(tmp_path):
    m = tiny_motion(joints=("pelvis", "LF", "knee"))
    write_trc(m, tmp_path / "m.trc")
    data = read_trc_data(tmp_path / "m.trc", up_axis="z")
    assert list(data.markers_world_m) == ["pelvis", "knee", "LF", "RF", "LH", "RH", "com"]
    np.testing.assert_allclose(data.markers_world_m["LF"], m.points_world_m["LF"], atol=TOL_M)


def test_contacts_must_name_every_limb(tmp_path):
    with pytest.raises(ConfigError, match=r"missing \['RH'\]"):
        write_motion_json(tiny_motion(), tmp_path / "m.json", motion_id="m", contacts_s={"LF": [], "RF": [], "LH": []})
    with pytest.raises(ConfigError, match=r"contacts_s\['LF'\]\[0\]"):
        write_motion_json(tiny_motion(), tmp_path / "m.json", motion_id="m", contacts_s={**NO_CONTACTS, "LF": [[0.5, 0.1]]})


# ----------------------------------------------------------------------------- determinism


def test_exporting_twice_gives_identical_bytes(synthetic_two, exported, tmp_path):
    out, _ = exported
    items = [(m, contact_intervals_s(m.times_s, m.contacts_truth)) for m in synthetic_two]
    export_motions(items, tmp_path)
    names = sorted(p.name for p in out.iterdir())
    assert names == sorted(p.name for p in tmp_path.iterdir())
    for name in names:
        assert (out / name).read_bytes() == (tmp_path / name).read_bytes(), name
    export_motions(items, tmp_path)  # and over an earlier export in the same folder
    for name in names:
        assert (out / name).read_bytes() == (tmp_path / name).read_bytes(), name
