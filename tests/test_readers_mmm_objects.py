"""MMM 2.0 files written here: a tiny subject, environment objects -> Surfaces, legacy == 2.0."""

from __future__ import annotations

import numpy as np

from conftest import shared_path
from motionlm.motion import read_motion
from motionlm.motion.readers import read_mmm


def model():
    return shared_path("data", "real", "kit-mmm", "mmm_model_winter.xml")


def measurement(t, root_mm, rpy, joints=None, markers=None):
    inner = ""
    if root_mm is not None:
        inner += f"<RootPosition>{' '.join(map(str, root_mm))}</RootPosition><RootRotation>{' '.join(map(str, rpy))}</RootRotation>"
    if joints is not None:
        inner += f"<JointPosition>{' '.join(map(str, joints))} </JointPosition>"
    for name, xyz in (markers or {}).items():
        inner += f"<MarkerPosition name='{name}'>{' '.join(map(str, xyz))}</MarkerPosition>"
    return f'<Measurement timestep="{t}">{inner}</Measurement>'


def subject(times, joint_names, q):
    pose = "".join(measurement(t, (100.0 * k, 0.0, 950.0), (0, 0, np.pi / 2)) for k, t in enumerate(times))
    kin = "".join(measurement(t, None, None, joints=q[k]) for k, t in enumerate(times))
    conf = "".join(f'<Joint name="{n}"/>' for n in joint_names)
    return (
        '<Motion name="subject" synchronized="true"><Model path="mmm.xml"><ModelProcessorConfig type="Winter">'
        "<Height>1.75</Height><Mass>70</Mass></ModelProcessorConfig></Model><Sensors>"
        f'<Sensor type="ModelPose" version="1.0"><Configuration/><Data>{pose}</Data></Sensor>'
        f'<Sensor type="Kinematic" version="1.0"><Configuration>{conf}</Configuration><Data>{kin}</Data></Sensor>'
        "</Sensors></Motion>"
    )


def obj(name, markers_mm, times):
    data = "".join(measurement(t, None, None, markers=markers_mm) for t in times)
    return (f'<Motion name="{name}" type="object"><Model path="objects/{name}.xml"/><Sensors>'
            f'<Sensor type="MoCapMarker" version="1.0"><Configuration/><Data>{data}</Data></Sensor></Sensors></Motion>')


def write_scene(tmp_path, objects_xml: str) -> object:
    times = [0.0, 0.01, 0.02]
    names = ["LKx_joint", "BPx_joint"]
    q = [[0.0, 0.0], [0.3, 0.1], [0.6, 0.2]]
    p = tmp_path / "scene.xml"
    p.write_text(f'<?xml version="1.0"?>\n<MMM version="2.0" name="scene">{subject(times, names, q)}{objects_xml}</MMM>\n')
    return p


def test_environment_objects_become_surfaces(tmp_path):
    t = [0.0, 0.01, 0.02]
    rail = obj("handrail_left", {"a": (0, 500, 950), "b": (3000, 500, 950)}, t)
    table = obj("Table", {"c1": (0, -600, 750), "c2": (1200, -600, 750), "c3": (0, -1200, 740), "c4": (1200, -1200, 750)}, t)
    crate = obj("crate", {"m": (0, 0, 300)}, t)
    m = read_motion(write_scene(tmp_path, rail + table + crate), model=model())
    kinds = {s.name: s for s in m.surfaces}
    assert set(kinds) == {"floor", "handrail_left", "Table"}
    r = kinds["handrail_left"]
    assert r.kind == "handrail" and r.shape == "segment"
    np.testing.assert_allclose([r.p0_m, r.p1_m], [[0, 0.5, 0.95], [3.0, 0.5, 0.95]])
    tb = kinds["Table"]
    assert tb.kind == "table" and tb.shape == "box"
    np.testing.assert_allclose(tb.center_m, (0.6, -0.9, 0.75))
    np.testing.assert_allclose(tb.half_extent_m, (0.6, 0.3))
    assert any("crate" in note and "objects=" in note for note in m.meta["objects_ignored"])
    # the objects option names the kind of an object the reader cannot guess
    m2 = read_mmm(write_scene(tmp_path, crate), model=model(), objects={"crate": "beam"})
    assert [s.kind for s in m2.surfaces] == ["floor", "beam"]


def test_tiny_mmm2_subject_reads_and_scales_by_its_height(tmp_path):
    m = read_mmm(write_scene(tmp_path, ""), model=model())
    assert m.n_frames == 3 and m.meta["subject_height_m"] == 1.75 and m.meta["subject_mass_kg"] == 70
    np.testing.assert_allclose(m.points_world_m["pelvis"][:, 0], [0.0, 0.1, 0.2])
    # yaw = 90 deg turns the model's +y facing to world -x
    np.testing.assert_allclose(m.R_world_body[0, :, 0], [-1.0, 0.0, 0.0], atol=1e-9)
    # bending the left knee lifts the left sole; the right one stays where it is
    assert m.points_world_m["LF"][2, 2] > m.points_world_m["LF"][0, 2] + 0.02
    np.testing.assert_allclose(m.points_world_m["RF"][:, 1:], np.broadcast_to(m.points_world_m["RF"][0, 1:], (3, 2)), atol=1e-9)


def test_legacy_and_mmm2_layouts_of_the_same_frames_give_the_same_motion(tmp_path):
    names = ["LKx_joint", "RSx_joint", "BTz_joint"]
    q = [[0.1, 0.2, 0.3], [0.2, -0.1, 0.0]]
    frames = "".join(
        f"<MotionFrame><Timestep>{t}</Timestep><RootPosition>{10 * k} 20 930 </RootPosition>"
        f"<RootRotation>0.01 0.02 0.3</RootRotation><JointPosition>{' '.join(map(str, q[k]))} </JointPosition></MotionFrame>"
        for k, t in enumerate([0.0, 0.01])
    )
    legacy = (f"<?xml version='1.0'?>\n<MMM><Motion name='s'><Model><File>mmm.xml</File></Model>"
              "<ModelProcessorConfig type='Winter'><Height>1.7</Height><Mass>60</Mass></ModelProcessorConfig><JointOrder>"
              + "".join(f"<Joint name='{n}'/>" for n in names) + f"</JointOrder><MotionFrames>{frames}</MotionFrames></Motion></MMM>\n")
    pose = "".join(measurement(t, (10 * k, 20, 930), (0.01, 0.02, 0.3)) for k, t in enumerate([0.0, 0.01]))
    kin = "".join(measurement(t, None, None, joints=q[k]) for k, t in enumerate([0.0, 0.01]))
    v2 = ('<MMM version="2.0"><Motion name="s"><Model path="mmm.xml"><ModelProcessorConfig type="Winter"><Height>1.7</Height>'
          '<Mass>60</Mass></ModelProcessorConfig></Model><Sensors>'
          f'<Sensor type="ModelPose"><Data>{pose}</Data></Sensor><Sensor type="Kinematic"><Configuration>'
          + "".join(f'<Joint name="{n}"/>' for n in names) + f"</Configuration><Data>{kin}</Data></Sensor></Sensors></Motion></MMM>")
    (tmp_path / "a.xml").write_text(legacy)
    (tmp_path / "b.xml").write_text(v2)
    a = read_mmm(tmp_path / "a.xml", model=model())
    b = read_mmm(tmp_path / "b.xml", model=model())
    assert a.meta["format"] == "mmm-legacy" and b.meta["format"] == "mmm2"
    for name in ("LF", "RF", "LH", "RH", "pelvis", "LH/wrist"):
        np.testing.assert_allclose(a.points_world_m[name], b.points_world_m[name], atol=1e-12)
    np.testing.assert_allclose(a.com_world_m, b.com_world_m, atol=1e-12)
