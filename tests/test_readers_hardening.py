"""Regressions from fuzzing the readers: each bad file raises MotionFormatError naming the place,
never a builtin exception, a half-read motion or an infinite value."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from conftest import shared_path
from motionlm.errors import MotionFormatError
from motionlm.motion.readers import read_body_model, read_bvh, read_deepmimic, read_grf, read_mmm, read_trc
from motionlm.motion.readers import trc as trc_module
from motionlm.motion.readers.bvh import read_bvh_data

from test_readers_bvh import full_body_bvh


def real(*parts):
    return shared_path("data", "real", *parts)


def model():
    return real("kit-mmm", "mmm_model_winter.xml")


def write(tmp_path, name, data):
    p = tmp_path / name
    (p.write_bytes if isinstance(data, bytes) else p.write_text)(data)
    return p


def raises(path, pattern, fn, **kw):
    with pytest.raises(MotionFormatError) as info:
        fn(path, **kw)
    msg = str(info.value)
    assert str(path) in msg and re.search(pattern, msg), msg
    return msg


def trc_lines():
    return real("opensim", "rajagopal_walk.trc").read_text().splitlines()


def trc_with(tmp_path, name, change):
    lines = trc_lines()
    change(lines)
    return write(tmp_path, name, "\n".join(lines) + "\n")


def set_field(lines, i, j, value):
    f = lines[i].split("\t")
    f[j] = value
    lines[i] = "\t".join(f)


def bvh_text(n=6, fmt="{:.4f}"):
    head = full_body_bvh(2).split("MOTION")[0]
    vals = np.random.default_rng(1).uniform(-20, 20, (n, 54))
    vals[:, 1] = 100.0
    return head + f"MOTION\nFrames: {n}\nFrame Time: 0.01\n" + "\n".join(" ".join(fmt.format(v) for v in r) for r in vals) + "\n"


# ----------------------------------------------------------------------------- MMM


def legacy_with(tmp_path, name, old, new):
    """Motion 395 with the first ``old`` replaced by ``new``."""
    text = real("kit-mmm", "walking_medium01_motion395.xml").read_text()
    assert old in text
    return write(tmp_path, name, text.replace(old, new, 1))


def test_a_non_utf8_byte_deep_in_an_mmm_file_is_a_format_error(tmp_path):
    text = real("kit-mmm", "walking_medium01_motion395.xml").read_bytes()
    i = text.index(b"<RootPosition>", 20000) + len(b"<RootPosition>")
    p = write(tmp_path, "latin.xml", text[:i] + b"\xff" + text[i:])
    raises(p, r"XML", read_mmm, model=model())
    m = model().read_bytes()
    q = write(tmp_path, "latin_model.xml", m[:50000] + b"\xe9" + m[50000:])
    raises(q, r"XML", read_body_model)


def test_a_misplaced_motion_frame_end_tag_is_an_error_not_dropped_frames(tmp_path):
    text = real("kit-mmm", "walking_medium01_motion395.xml").read_text()
    # frame 10's end tag moved behind frame 12: frames 11 and 12 nest inside frame 10 (well-formed XML)
    starts = [m.start() for m in re.finditer("<MotionFrame>", text)]
    end10 = text.index("</MotionFrame>", starts[10])
    end12 = text.index("</MotionFrame>", starts[12]) + len("</MotionFrame>")
    moved = text[:end10] + text[end10 + len("</MotionFrame>"):end12] + "</MotionFrame>" + text[end12:]
    p = write(tmp_path, "nested.xml", moved)
    raises(p, r"line \d+, <MotionFrame>: sits inside <MotionFrame>; expected each <MotionFrame> directly in <MotionFrames> "
              r"\(is a </MotionFrame> misplaced\?\)", read_mmm, model=model())


def test_mmm_root_position_of_1e308_is_rejected_not_an_infinite_com(tmp_path):
    p = legacy_with(tmp_path, "huge.xml", "<RootPosition>1141.8 ", "<RootPosition>1e308 ")
    raises(p, r"line \d+, <RootPosition> of <MotionFrame> 1: holds 1e\+308; expected finite values within \+-1e\+08 mm", read_mmm, model=model())


def test_mmm_duplicate_timesteps_and_duplicate_values_are_errors(tmp_path):
    p = legacy_with(tmp_path, "dup.xml", "<Timestep>0.02</Timestep>", "<Timestep>0.01</Timestep>")
    raises(p, r"<MotionFrame> 2: time 0\.01 s after 0\.01 s; expected strictly increasing times", read_mmm, model=model())
    q = legacy_with(tmp_path, "twice.xml", "<Timestep>0.02</Timestep>", "<Timestep>0.02</Timestep><Timestep>0.02</Timestep>")
    raises(q, r"<MotionFrame> 2: holds <Timestep> twice", read_mmm, model=model())


def test_mmm2_measurement_outside_its_data_element_is_an_error(tmp_path):
    text = real("kit-mmm", "wave_left01.mmm2.xml").read_text()
    p = write(tmp_path, "out.xml", text.replace("<Data>", "<Data></Data><Measurement timestep='9'/><Data>", 1))
    raises(p, r"<Measurement>: sits inside <Sensor>; expected each <Measurement> directly in <Data>", read_mmm, model=model())


# ----------------------------------------------------------------------------- TRC / MOT


def test_trc_whose_first_time_is_nan_names_the_line(tmp_path):
    p = trc_with(tmp_path, "nan_t0.trc", lambda lines: set_field(lines, 6, 1, "NaN"))
    raises(p, r"line 7, column 2 \(Time\): NaN or inf \('NaN'\); expected a finite number", read_trc)


@pytest.mark.parametrize("rate", ["NaN", "0", "-1", "inf"])
def test_trc_data_rate_must_be_a_positive_finite_rate(tmp_path, rate):
    def change(lines):
        f = lines[2].split("\t")
        f[0] = rate
        lines[2] = "\t".join(f)
    raises(trc_with(tmp_path, "rate.trc", change), r"line 3 \(DataRate\): DataRate is \S+; expected a frame rate in \(0, 1e\+06\] Hz", read_trc)


def test_trc_camera_rate_is_checked_too(tmp_path):
    raises(trc_with(tmp_path, "cam.trc", lambda lines: lines.__setitem__(2, lines[2].replace("  100.0\t\t  100.0", "  100.0\t\t  -1", 1))),
           r"CameraRate is -1;", read_trc)


def test_trc_times_must_increase_strictly(tmp_path):
    p = trc_with(tmp_path, "dup.trc", lambda lines: set_field(lines, 20, 1, lines[19].split("\t")[1]))
    raises(p, r"line 21, column 2 \(Time\): time 0\.13 s after 0\.13 s; expected strictly increasing times", read_trc)


def test_trc_coordinate_of_1e308_is_rejected(tmp_path):
    p = trc_with(tmp_path, "huge.trc", lambda lines: set_field(lines, 30, 7, "1e308"))
    raises(p, r"line 31: a marker coordinate holds 1e\+305; expected finite values within \+-1e\+05 m", read_trc)


def test_trc_cut_inside_its_last_number_is_truncated(tmp_path):
    text = real("opensim", "rajagopal_walk.trc").read_text()
    assert text.endswith("-296.859\n")
    for cut in (2, 3, 5):  # "-296.85", "-296.8", "-296"
        p = write(tmp_path, f"cut{cut}.trc", text[: -cut])
        raises(p, r"the last line ends without a line break .*looks cut inside its last number", read_trc)
    # the same file without its final line break is complete, and reads
    whole = write(tmp_path, "no_newline.trc", text[:-1])
    assert read_trc(whole).n_frames == 238


def test_mot_cut_inside_its_last_number_is_truncated(tmp_path):
    text = real("opensim", "rajagopal_walk_grf.mot").read_text().rstrip("\n")
    raises(write(tmp_path, "cut.mot", text[:-2]), r"looks cut inside its last number", read_grf)
    assert len(read_grf(write(tmp_path, "whole.mot", text)).times_s) == 4778


def test_a_memory_error_becomes_a_format_error_naming_the_file_and_its_size(tmp_path, monkeypatch):
    def no_memory(*args, **kwargs):
        raise MemoryError

    monkeypatch.setattr(trc_module, "parse_rows", no_memory)
    raises(real("opensim", "rajagopal_walk.trc"), r"out of memory reading this 0\.2 MiB file", read_trc)


# ----------------------------------------------------------------------------- BVH


@pytest.mark.parametrize("frames", ["inf", "nan", "-1", "2.5", "1e3", ""])
def test_bvh_frames_must_be_a_whole_number(tmp_path, frames):
    p = write(tmp_path, "frames.bvh", bvh_text().replace("Frames: 6", f"Frames: {frames}"))
    raises(p, r"Frames must be a whole number >= 2", read_bvh)


@pytest.mark.parametrize("dt", ["0", "-1", "nan", "inf", "1e-9"])
def test_bvh_frame_time_must_be_a_positive_finite_time(tmp_path, dt):
    p = write(tmp_path, "dt.bvh", bvh_text().replace("Frame Time: 0.01", f"Frame Time: {dt}"))
    raises(p, r"Frame Time must be a finite time in \[1e-06, 1e\+07\] s", read_bvh)


def test_a_5000_joint_bvh_hierarchy_parses_without_recursion(tmp_path):
    n = 5000
    text = "HIERARCHY\nROOT J0\n{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    text += "".join(f"JOINT J{k}\n{{\nOFFSET 0 0.01 0\nCHANNELS 1 Zrotation\n" for k in range(1, n))
    text += "End Site\n{\nOFFSET 0 1 0\n}\n" + "}\n" * n
    text += "MOTION\nFrames: 2\nFrame Time: 0.01\n" + ("0 " * (6 + n - 1) + "\n") * 2
    data = read_bvh_data(write(tmp_path, "deep.bvh", text))
    assert len(data.joints) == n + 1 and data.joints[-1].parent == n - 1
    m = read_bvh(tmp_path / "deep.bvh", mapping={"pelvis": "J0", "LF": "J1", "RF": "J2", "LH": "J3", "RH": "J4"})
    assert m.n_frames == 2


def test_bvh_huge_value_and_cut_last_number(tmp_path):
    text = bvh_text()
    lines = text.splitlines()
    f = lines[-2].split()
    f[0] = "1e308"
    lines[-2] = " ".join(f)
    raises(write(tmp_path, "huge.bvh", "\n".join(lines) + "\n"), r"line \d+: a channel value holds 1e\+308", read_bvh)
    raises(write(tmp_path, "cut.bvh", text.rstrip("\n")[:-2]), r"looks cut inside its last number", read_bvh)
    assert read_bvh(write(tmp_path, "whole.bvh", text.rstrip("\n"))).n_frames == 6


# ----------------------------------------------------------------------------- DeepMimic


def test_deeply_nested_json_is_a_format_error(tmp_path):
    p = write(tmp_path, "deep.txt", '{"Frames": ' + "[" * 100000 + "]" * 100000 + "}")
    raises(p, r"nested too deeply", read_deepmimic)


def test_deepmimic_huge_values_and_zero_durations(tmp_path):
    doc = json.loads(real("deepmimic", "humanoid3d_walk.txt").read_text())
    huge = dict(doc, Frames=[f[:1] + [1e308] + f[2:] if k == 4 else f for k, f in enumerate(doc["Frames"])])
    raises(write(tmp_path, "huge.txt", json.dumps(huge)), r'"Frames"\[4\]: a value holds 1e\+308', read_deepmimic)
    big_int = json.dumps(doc).replace("0.8475", "1" + "0" * 400, 1)
    raises(write(tmp_path, "int.txt", big_int), r"beyond the float range", read_deepmimic)
    zero = dict(doc, Frames=[[0.0] + f[1:] if k == 3 else f for k, f in enumerate(doc["Frames"])])
    raises(write(tmp_path, "zero.txt", json.dumps(zero)), r'"Frames"\[3\]\[0\]: frame duration dt must be >= 1e-06 s', read_deepmimic)
