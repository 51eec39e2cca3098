"""Every reader rejects bad input with a MotionFormatError naming the file, the place and the expectation."""

from __future__ import annotations

import json
import re

import pytest

from conftest import shared_path
from motionlm.errors import MotionFormatError
from motionlm.motion import read_motion
from motionlm.motion.readers import read_body_model, read_bvh, read_deepmimic, read_grf, read_mmm, read_trc

from test_readers_bvh import TWO_BONE, full_body_bvh

MAP2 = {"pelvis": "A", "LF": "B", "RF": "B", "LH": "B_End", "RH": "B_End"}


def real(*parts):
    return shared_path("data", "real", *parts)


def model():
    return real("kit-mmm", "mmm_model_winter.xml")


def edit(tmp_path, src, name, change):
    text = src.read_text() if hasattr(src, "read_text") else src
    out = tmp_path / name
    out.write_text(change(text))
    return out


def raises(path, pattern, fn=read_motion, **kw):
    """The call raises MotionFormatError whose message names ``path`` and matches ``pattern``."""
    with pytest.raises(MotionFormatError) as info:
        fn(path, **kw)
    msg = str(info.value)
    assert str(path) in msg, msg
    assert re.search(pattern, msg), msg
    return msg


# ----------------------------------------------------------------------------- any file


def test_a_file_of_no_known_format_is_rejected(tmp_path):
    p = tmp_path / "notes.trc"  # the name says TRC, the content does not
    p.write_text("just some notes\n1 2 3\n")
    raises(p, r"line 1: not a known motion format .*expected an MMM XML")


def test_an_empty_file_is_rejected(tmp_path):
    p = tmp_path / "empty.xml"
    p.write_bytes(b"")
    raises(p, r"not a known motion format")


def test_the_model_and_force_files_are_recognised_and_redirected():
    raises(model(), r"model \(<Robot>\), not a motion; pass it as model=")
    raises(real("opensim", "rajagopal_walk_grf.mot"), r"MOT force-plate file, not a motion; pass it as grf=")


# ----------------------------------------------------------------------------- TRC / MOT

TRC = ("opensim", "rajagopal_walk.trc")


def test_truncated_trc_is_rejected(tmp_path):
    p = edit(tmp_path, real(*TRC), "cut.trc", lambda t: "\n".join(t.splitlines()[:100]) + "\n")
    raises(p, r"NumFrames=238 but the file holds 94 frame rows; is it truncated")


def test_trc_row_cut_mid_line_names_the_line(tmp_path):
    def cut(t):
        lines = t.splitlines()
        lines[50] = "\t".join(lines[50].split("\t")[:60])
        return "\n".join(lines) + "\n"
    raises(edit(tmp_path, real(*TRC), "short.trc", cut), r"line 51: expected 125 tab-separated columns .* got 60")


def test_trc_malformed_number_names_line_column_and_marker(tmp_path):
    def bad(t):
        lines = t.splitlines()
        f = lines[20].split("\t")
        f[5] = "12.3.4"
        lines[20] = "\t".join(f)
        return "\n".join(lines) + "\n"
    raises(edit(tmp_path, real(*TRC), "bad.trc", bad), r"line 21, column 6 \(L\.Shoulder\.X\): expected a number, got '12\.3\.4'")


def test_trc_nan_in_a_used_marker_is_rejected(tmp_path):
    def nan(t):
        lines = t.splitlines()
        names = lines[3].split("\t")
        col = names.index("L.Heel")
        f = lines[30].split("\t")
        f[col] = "NaN"
        lines[30] = "\t".join(f)
        return "\n".join(lines) + "\n"
    raises(edit(tmp_path, real(*TRC), "nan.trc", nan), r"line 31 \(marker L\.Heel\): marker 'L\.Heel' \(role L\.Heel\) has a gap or NaN at frame 24")


def test_trc_without_the_needed_markers_asks_for_a_marker_mapping(tmp_path):
    p = edit(tmp_path, real(*TRC), "renamed.trc", lambda t: t.replace("L.Heel", "LeftHeelMarker"))
    raises(p, r"no marker for role\(s\) \['L\.Heel'\].*pass markers=")
    m = read_trc(p, markers={"L.Heel": "LeftHeelMarker"})
    assert "LF/heel" in m.points_world_m


def test_trc_wrong_marker_count_in_header(tmp_path):
    p = edit(tmp_path, real(*TRC), "count.trc", lambda t: t.replace("    41\t", "    40\t", 1))
    raises(p, r"line 4: header says NumMarkers=40 but the line names 41 markers")


def test_trc_unknown_units(tmp_path):
    p = edit(tmp_path, real(*TRC), "units.trc", lambda t: t.replace(" mm\t", " furlongs\t", 1))
    raises(p, r"line 3 \(Units\): unknown length unit 'furlongs'")


def test_trc_reader_called_on_another_format(tmp_path):
    raises(real("deepmimic", "humanoid3d_walk.txt"), r"line 1: expected a TRC header starting with 'PathFileType'", fn=read_trc)


def test_mot_truncated_malformed_and_missing_columns(tmp_path):
    mot = real("opensim", "rajagopal_walk_grf.mot")
    cut = edit(tmp_path, mot, "cut.mot", lambda t: "\n".join(t.splitlines()[:2000]) + "\n")
    raises(cut, r"nRows=4778 but the file holds 1993 rows; is it truncated", fn=read_grf)

    def bad(t):
        lines = t.splitlines()
        lines[500] = lines[500].replace("0.000000", "zero", 1)
        return "\n".join(lines) + "\n"
    raises(edit(tmp_path, mot, "bad.mot", bad), r"line 501, column \d+ \(ground_force_\w+\): expected a number, got .zero.", fn=read_grf)
    nohdr = edit(tmp_path, mot, "nohdr.mot", lambda t: t.replace("endheader", "end"))
    raises(nohdr, r"no 'endheader' line", fn=read_grf)
    raises(mot, r"no column 'ground_force_x_vy' for LF", fn=read_grf, columns={"LF": "ground_force_x_vy"})
    # and through read_trc, the truncated plates fail the whole read (no half-read motion)
    with pytest.raises(MotionFormatError, match="cut.mot"):
        read_trc(real(*TRC), grf=cut)


# ----------------------------------------------------------------------------- MMM legacy / 2.0

LEGACY = ("kit-mmm", "walking_medium01_motion395.xml")
MMM2 = ("kit-mmm", "wave_left01.mmm2.xml")


def test_truncated_mmm_xml_is_rejected(tmp_path):
    p = edit(tmp_path, real(*LEGACY), "cut.xml", lambda t: t[: len(t) // 2])
    raises(p, r"line \d+: malformed XML .*is the file truncated", model=model())


def test_mmm_wrong_joint_count_names_the_frame(tmp_path):
    def drop(t):
        i = t.index("<JointPosition>", t.index("<Timestep>0.05</Timestep>"))
        j = t.index(" ", i)
        return t[:i] + "<JointPosition>" + t[j + 1:]
    msg = raises(edit(tmp_path, real(*LEGACY), "count.xml", drop), r"line \d+, <JointPosition> of <MotionFrame> 5: expected 44 values, got 43", model=model())
    assert "JointPosition" in msg


def test_mmm_malformed_number_and_nan(tmp_path):
    bad = edit(tmp_path, real(*LEGACY), "num.xml", lambda t: t.replace("<RootPosition>1141.8 ", "<RootPosition>1141,8 ", 1))
    raises(bad, r"line \d+, <RootPosition> of <MotionFrame> 1: expected numbers, got '1141,8'", model=model())
    nan = edit(tmp_path, real(*LEGACY), "nan.xml", lambda t: t.replace("<RootPosition>1141.8 ", "<RootPosition>nan ", 1))
    raises(nan, r"line \d+, <RootPosition> of <MotionFrame> 1: holds NaN or inf; expected finite numbers", model=model())


def test_mmm_unknown_joint_is_an_unknown_model_node(tmp_path):
    p = edit(tmp_path, real(*LEGACY), "unknown.xml", lambda t: t.replace("<Joint name='LKx_joint'/>", "<Joint name='LKnee_joint'/>"))
    raises(p, r"<JointOrder>: unknown model node\(s\) \['LKnee_joint'\]", model=model())


def test_mmm_missing_model_file_asks_for_the_model_option(tmp_path):
    p = edit(tmp_path, real(*LEGACY), "alone.xml", lambda t: t)
    raises(p, r"reference model '\.\./\.\./Models/Winter/mmm\.xml' is not found .*pass model=")


def test_mmm_missing_timestep_and_root(tmp_path):
    p = edit(tmp_path, real(*LEGACY), "nots.xml", lambda t: t.replace("<Timestep>0.02</Timestep>", "", 1))
    raises(p, r"<MotionFrame> 2: lacks <Timestep>", model=model())


def test_mmm2_wrong_joint_count_and_unsynchronised_sensors(tmp_path):
    def drop(t):
        i = t.index("<JointPosition>", t.index('<Measurement timestep="0.03">', t.index('type="Kinematic"')))
        j = t.index(" ", i)
        return t[:i] + "<JointPosition>" + t[j + 1:]
    raises(edit(tmp_path, real(*MMM2), "count2.xml", drop), r"line \d+, <JointPosition> of <Measurement> 3 of <Sensor type='Kinematic'>: expected 44 values, got 43", model=model())

    def shift(t):
        k = t.index('type="Kinematic"')
        return t[:k] + t[k:].replace('timestep="0.03"', 'timestep="0.035"', 1)
    raises(edit(tmp_path, real(*MMM2), "sync.xml", shift), r"timesteps differ from the ModelPose sensor's", model=model())


def test_model_xml_unknown_child_node_and_bad_matrix(tmp_path):
    p = edit(tmp_path, model(), "m1.xml", lambda t: t.replace("<Child name='BLNx_joint'/>", "<Child name='BLNq_joint'/>", 1))
    raises(p, r"line \d+, <Child name='BLNq_joint'> of 'BLNsegment_joint': unknown model node", fn=read_body_model)
    q = edit(tmp_path, model(), "m2.xml", lambda t: t.replace("c4='22'", "c4='2x2'", 1))
    raises(q, r"<row3 c4=\.\.\.>: expected a number, got '2x2'", fn=read_body_model)
    r = edit(tmp_path, model(), "m3.xml", lambda t: t[:5000])
    raises(r, r"malformed XML", fn=read_body_model)
    # a motion read with the broken model fails too, naming the model file
    raises(q, r"expected a number", fn=lambda path, **k: read_mmm(real(*LEGACY), model=path))


# ----------------------------------------------------------------------------- DeepMimic

WALK = ("deepmimic", "humanoid3d_walk.txt")


def test_deepmimic_truncated_json(tmp_path):
    p = edit(tmp_path, real(*WALK), "cut.txt", lambda t: t[: len(t) // 2])
    raises(p, r"line \d+, column \d+: malformed JSON .*truncated")


def test_deepmimic_wrong_value_count_nan_and_strings(tmp_path):
    doc = json.loads(real(*WALK).read_text())
    short = dict(doc, Frames=[f[:43] if k == 3 else f for k, f in enumerate(doc["Frames"])])
    raises(edit(tmp_path, json.dumps(short), "short.txt", lambda t: t), r'"Frames"\[3\]: expected 44 numbers .* got 43')
    nan = dict(doc, Frames=[[float("nan")] * 44 if k == 7 else f for k, f in enumerate(doc["Frames"])])
    raises(edit(tmp_path, json.dumps(nan), "nan.txt", lambda t: t), r'"Frames"\[7\]: holds NaN or inf')
    word = dict(doc, Frames=[f[:10] + ["x"] + f[11:] if k == 2 else f for k, f in enumerate(doc["Frames"])])
    raises(edit(tmp_path, json.dumps(word), "word.txt", lambda t: t), r'"Frames"\[2\]\[10\]: expected a number, got \'x\'')
    zero = dict(doc, Frames=[f[:4] + [0, 0, 0, 0] + f[8:] if k == 1 else f for k, f in enumerate(doc["Frames"])])
    raises(edit(tmp_path, json.dumps(zero), "zero.txt", lambda t: t), r'"Frames"\[1\] \(root quaternion\): is zero')


def test_deepmimic_json_without_frames(tmp_path):
    p = tmp_path / "clip.json"
    p.write_text('{"Frames": 3}')
    raises(p, r'"Frames": expected a list of at least 2 frames')


# ----------------------------------------------------------------------------- BVH


def test_bvh_truncated_in_the_hierarchy(tmp_path):
    p = tmp_path / "cut.bvh"
    p.write_text(TWO_BONE[:120])
    raises(p, r"file ends inside HIERARCHY; expected .*truncated", mapping=MAP2)


def test_bvh_truncated_frames(tmp_path):
    p = tmp_path / "frames.bvh"
    p.write_text(TWO_BONE.replace("Frames: 2", "Frames: 3"))
    raises(p, r"'Frames: 3' but the file holds 2 frame rows; is it truncated", mapping=MAP2)


def test_bvh_wrong_channel_count_unknown_channel_bad_numbers(tmp_path):
    p = tmp_path / "cols.bvh"
    p.write_text(TWO_BONE.replace("1 2 3 90 0 0 90 0 0", "1 2 3 90 0 0 90 0"))
    raises(p, r"line 19: frame 0: expected 9 channel values .* got 8", mapping=MAP2)
    q = tmp_path / "chan.bvh"
    q.write_text(TWO_BONE.replace("Zrotation Xrotation Yrotation\n    End", "Zrotation Xrotation Wrotation\n    End"))
    raises(q, r"line 9: joint 'B': unknown channel 'Wrotation'", mapping=MAP2)
    r = tmp_path / "num.bvh"
    r.write_text(TWO_BONE.replace("OFFSET 0 10 0\n    CHANNELS", "OFFSET 0 1O 0\n    CHANNELS"))
    raises(r, r"line 8: expected a number \(OFFSET component\), got '1O'", mapping=MAP2)
    s = tmp_path / "nan.bvh"
    s.write_text(TWO_BONE.replace("0 0 0 0 0 0 0 90 0", "0 0 0 0 nan 0 0 90 0"))
    raises(s, r"line 20: frame 1: NaN or inf", mapping=MAP2)


def test_bvh_missing_motion_section(tmp_path):
    p = tmp_path / "nomotion.bvh"
    p.write_text(full_body_bvh().split("MOTION")[0])
    raises(p, r"file ends inside HIERARCHY; expected 'MOTION'|expected MOTION")


# ----------------------------------------------------------------------------- encoding and XML roots


@pytest.mark.parametrize("reader, head, expected", [
    (read_trc, b"PathFileType\t4\t(X/Y/Z)\tx.trc\n", "a TRC marker file"),
    (read_grf, b"name x\nendheader\n", "a MOT file"),
    (read_bvh, b"HIERARCHY\nROOT A\n", "a BVH file"),
    (read_deepmimic, b'{"Frames": []}\n', "a DeepMimic JSON clip"),
])
def test_a_text_file_that_is_not_utf8_is_rejected_by_its_reader(tmp_path, reader, head, expected):
    p = tmp_path / "latin1.txt"
    p.write_bytes(head + "caf\u00e9 \xff\n".encode("latin-1"))
    raises(p, rf"not a UTF-8 text file; expected {re.escape(expected)}$", fn=reader)


def test_an_xml_file_with_the_wrong_root_is_rejected_by_the_mmm_readers(tmp_path):
    p = tmp_path / "other.xml"
    p.write_text("<?xml version='1.0'?>\n<Robot RootNode='a'><RobotNode name='a'/></Robot>\n")
    raises(p, r"line 2: root element is <Robot>; expected <MMM>$", fn=read_mmm)
    q = tmp_path / "motion.xml"
    q.write_text("<MMM>\n</MMM>\n")
    raises(q, r"line 1: root element is <MMM>; expected <Robot> \(an MMM reference model\)$", fn=read_body_model)
