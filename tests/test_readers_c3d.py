"""The C3D reader: a C3D file written (with the c3d package) from the real OpenSim walk reads as
the TRC does; units, axes, gaps and malformed files are handled (MotionFormatError, never a
builtin exception or a half-read motion)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from conftest import shared_path
from motionlm.errors import MotionFormatError
from motionlm.motion import read_motion
from motionlm.motion.readers import detect_format, read_c3d
from motionlm.motion.readers.trc import read_trc_data
from motionlm.segmentation.contacts import detect_contacts

c3d = pytest.importorskip("c3d")

SRC = ("opensim", "rajagopal_walk.trc")


def real(*parts):
    return shared_path("data", "real", *parts)


def write_c3d(path, names, xyz, rate_hz, *, units="mm", screen=("+X", "+Z"), invalid=None, scale=-1.0):
    """A C3D file of trajectories xyz (T, N, 3) in ``units`` (the file's axes); invalid (T, N) bool
    marks points written with residual -1 (gaps)."""
    w = c3d.Writer(point_rate=rate_hz, point_units=units.ljust(4), point_scale=scale)
    w.set_point_labels(names)
    if screen is not None:
        w.set_screen_axis(*screen)
    for t, f in enumerate(xyz):
        p = np.zeros((len(names), 5), np.float32)
        p[:, :3] = f
        if invalid is not None:
            p[invalid[t], 3] = -1
        w.add_frames([(p, np.zeros((0, 0)))])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "No analog data found in file."
        with open(path, "wb") as fh:
            w.write(fh)
    return path


@pytest.fixture(scope="module")
def walk():
    """The real TRC's raw marker arrays: names, (T, N, 3) metres in the file's axes (y up), rate."""
    data = read_trc_data(real(*SRC), up_axis="z")
    names = list(data.markers_world_m)
    return names, np.stack([data.markers_world_m[n] for n in names], axis=1), data.frame_rate_hz


def zup(xyz):
    """y-up file coordinates to z up (x, -z, y), as a lab C3D file stores them."""
    return np.stack([xyz[..., 0], -xyz[..., 2], xyz[..., 1]], axis=-1)


def assert_same_motion(a, b, atol_m=5e-7):
    assert a.n_frames == b.n_frames
    np.testing.assert_allclose(a.times_s, b.times_s, atol=1e-9)
    assert set(a.points_world_m) == set(b.points_world_m)
    for name, arr in b.points_world_m.items():
        np.testing.assert_allclose(a.points_world_m[name], arr, atol=atol_m, err_msg=name)  # float32 rounding
    np.testing.assert_allclose(a.com_world_m, b.com_world_m, atol=atol_m)
    assert a.skeleton.names == b.skeleton.names and a.skeleton.parents == b.skeleton.parents
    np.testing.assert_allclose(a.skeleton.p_world_m, b.skeleton.p_world_m, atol=atol_m)
    ta, tb = detect_contacts(a), detect_contacts(b)
    for limb in tb.tracks:
        assert np.array_equal(ta.tracks[limb], tb.tracks[limb]), limb


def test_a_c3d_written_from_the_real_walk_reads_as_the_trc(tmp_path, walk):
    names, xyz, rate = walk
    p = write_c3d(tmp_path / "walk.c3d", names, zup(xyz) * 1000.0, rate)
    assert detect_format(p) == "c3d"
    m = read_motion(p)
    assert m.meta["format"] == "c3d" and m.meta["units_in_file"] == "mm" and m.meta["up_axis_in_file"] == "+Z"
    assert m.meta["marker_set"] == "opensim-rajagopal" and m.meta["frame_rate_hz"] == rate
    assert_same_motion(m, read_motion(real(*SRC)))


def test_the_skeleton_is_a_view_of_the_marker_block_not_a_copy(tmp_path, walk):
    """The C3D reader lays its markers out so that the skeleton's marker joints are read in place
    (issue 11: memory a small multiple of the file): the skeleton shares the markers' memory, the
    joints it computes (pelvis, neck) equal the points they are, and nothing stays writeable."""
    names, xyz, rate = walk
    m = read_motion(write_c3d(tmp_path / "walk.c3d", names, zup(xyz) * 1000.0, rate))
    sk = m.skeleton
    j = sk.names.index("L_heel")
    assert np.shares_memory(sk.p_world_m, m.points_world_m["LF/heel"])
    np.testing.assert_array_equal(sk.p_world_m[:, j], m.points_world_m["LF/heel"])
    np.testing.assert_array_equal(sk.p_world_m[:, sk.names.index("pelvis")], m.points_world_m["pelvis"])
    assert not sk.p_world_m.flags.writeable and not m.points_world_m["LF/heel"].flags.writeable
    with pytest.raises(ValueError):
        sk.p_world_m[0, 0, 0] = 1.0


@pytest.mark.parametrize("units,per_m", [("m", 1.0), ("cm", 100.0)])
def test_point_units_are_applied(tmp_path, walk, units, per_m):
    names, xyz, rate = walk
    m = read_motion(write_c3d(tmp_path / "u.c3d", names, zup(xyz) * per_m, rate, units=units))
    assert m.meta["units_in_file"] == units
    assert_same_motion(m, read_motion(real(*SRC)), atol_m=2e-6)


def test_the_up_axis_comes_from_the_screen_parameters_or_the_option(tmp_path, walk):
    names, xyz, rate = walk
    ref = read_motion(real(*SRC))
    yup = write_c3d(tmp_path / "y.c3d", names, xyz * 1000.0, rate, screen=("+X", "+Y"))
    assert_same_motion(read_motion(yup), ref)
    bare = write_c3d(tmp_path / "bare.c3d", names, xyz * 1000.0, rate, screen=None)
    assert read_motion(write_c3d(tmp_path / "bz.c3d", names, zup(xyz) * 1000.0, rate, screen=None)).meta["up_axis_in_file"] == "+Z (assumed)"
    m = read_motion(bare, up_axis="y")
    assert m.meta["up_axis_in_file"] == "+Y (given)"
    assert_same_motion(m, ref)


def test_integer_c3d_data_reads_within_its_scale(tmp_path, walk):
    names, xyz, rate = walk
    m = read_motion(write_c3d(tmp_path / "int.c3d", names, zup(xyz) * 1000.0, rate, scale=0.1))
    ref = read_motion(real(*SRC))
    np.testing.assert_allclose(m.points_world_m["LF"], ref.points_world_m["LF"], atol=1e-4)  # 0.1 mm steps


def test_invalid_points_are_gaps(tmp_path, walk):
    names, xyz, rate = walk
    invalid = np.zeros(xyz.shape[:2], dtype=bool)
    invalid[40, names.index("R.TH1")] = True  # a marker no role uses: dropped
    m = read_motion(write_c3d(tmp_path / "gap.c3d", names, zup(xyz) * 1000.0, rate, invalid=invalid))
    assert "marker/R.TH1" not in m.points_world_m and "marker/R.TH2" in m.points_world_m
    invalid[24, names.index("L.Heel")] = True  # a role's marker: an error naming the frame
    p = write_c3d(tmp_path / "gap2.c3d", names, zup(xyz) * 1000.0, rate, invalid=invalid)
    with pytest.raises(MotionFormatError, match=r"frame 25 \(marker L\.Heel\): marker 'L\.Heel' \(role L\.Heel\) has a gap"):
        read_c3d(p)


def test_a_c3d_with_unknown_markers_names_them_and_the_parameter(tmp_path, walk):
    names, xyz, rate = walk
    odd = [f"M{k}" for k in range(len(names))]
    p = write_c3d(tmp_path / "odd.c3d", odd, zup(xyz) * 1000.0, rate)
    with pytest.raises(MotionFormatError, match=r"parameter POINT:LABELS: no marker for role\(s\).*pass markers="):
        read_motion(p)


def test_truncated_and_foreign_files_raise_motion_format_errors(tmp_path, walk):
    names, xyz, rate = walk
    good = write_c3d(tmp_path / "g.c3d", names, zup(xyz) * 1000.0, rate).read_bytes()
    cut = tmp_path / "cut.c3d"
    cut.write_bytes(good[: len(good) // 2])
    with pytest.raises(MotionFormatError, match=r"cut\.c3d: header \(data block, frames\): .*is it truncated"):
        read_motion(cut)
    tiny = tmp_path / "tiny.c3d"
    tiny.write_bytes(good[:100])
    with pytest.raises(MotionFormatError, match=r"tiny\.c3d: header: not a C3D file"):
        read_c3d(tiny)
    with pytest.raises(MotionFormatError, match=r"not a C3D file"):
        read_c3d(real(*SRC))


def _mutate(data: bytes, draw) -> bytes:
    b = bytearray(data)
    kind = draw(st.sampled_from(["flip", "truncate", "zero_block", "nan", "huge"]))
    if kind == "truncate":
        return bytes(b[: draw(st.integers(0, len(b) - 1))])
    if kind == "zero_block":
        k = draw(st.integers(0, len(b) // 512 - 1))
        b[k * 512:(k + 1) * 512] = bytes(512)
        return bytes(b)
    pos = draw(st.integers(0, len(b) - 4))
    if kind == "flip":
        b[pos] ^= 1 << draw(st.integers(0, 7))
    else:
        b[pos:pos + 4] = np.array(np.nan if kind == "nan" else 3e38, np.float32).tobytes()
    return bytes(b)


@pytest.fixture(scope="module")
def small_c3d(tmp_path_factory, walk):
    names, xyz, rate = walk
    return write_c3d(tmp_path_factory.mktemp("c3d") / "s.c3d", names, zup(xyz[:40]) * 1000.0, rate).read_bytes()


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_mutated_c3d_files_give_a_motion_format_error_or_a_whole_motion(tmp_path, small_c3d, data):
    p = tmp_path / "m.c3d"
    p.write_bytes(_mutate(small_c3d, data.draw))
    try:
        m = read_c3d(p)
    except MotionFormatError as exc:
        assert str(p) in str(exc)
        return
    assert m.n_frames == 40  # never a half-read motion
    assert np.all(np.isfinite(m.com_world_m))


def test_c3d_without_point_units_infers_them_from_the_body_size(tmp_path, walk):
    """A C3D with a blank POINT:UNITS whose data are in metres is not read as a 1.7 mm person."""
    names, xyz, rate = walk
    path = write_c3d(tmp_path / "nounits.c3d", names, zup(xyz), rate, units="")
    m = read_motion(path)
    ref = read_motion(write_c3d(tmp_path / "m.c3d", names, zup(xyz), rate, units="m"))
    assert m.meta["units"] == "m" and m.meta["units_inferred"] is True and m.meta["units_in_file"] is None
    np.testing.assert_allclose(m.com_world_m, ref.com_world_m, atol=1e-6)
