"""A folder of recordings as a data source (data=folder), the plausibility report, strict mode,
the flight token class in Table I, and the reader messages of issue 11 (item 8)."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from motionlm.errors import ConfigError, MotionFormatError
from motionlm.motion.plausibility import PLAUSIBILITY_COLUMNS, measure_plausibility, plausibility_warnings
from motionlm.motion.readers import read_motion, read_motions, scan_folder
from motionlm.pipeline.prepare import run_prepare
from motionlm.prepare import data_config, open_motions, table1, table1_markdown
from tests.conftest import PROJECT_ROOT, shared_path

QUICK = {"figures": False, "gait_references": [], "progress": False}


def _copy_real(dst: Path, *parts: str) -> Path:
    """A writable copy of ../shared/data/real (or the sub-folders ``parts`` of it) under ``dst``."""
    src = shared_path("data", "real")
    if not parts:
        shutil.copytree(src, dst)
    for p in parts:
        shutil.copytree(src / p, dst / p)
    for f in dst.rglob("*"):
        f.chmod(0o755 if f.is_dir() else 0o644)
    return dst


@pytest.fixture(scope="module")
def real_copy(tmp_path_factory) -> Path:
    return _copy_real(tmp_path_factory.mktemp("folder") / "real")


# ---- discovery ------------------------------------------------------------------------------


def test_a_folder_of_mixed_formats_is_found_by_content_with_plates_and_model_paired(real_copy):
    scan = scan_folder(real_copy)
    got = [(f.relative_path, f.format, f.motion_id) for f in scan.motions]
    assert got == [
        ("deepmimic/humanoid3d_crawl.txt", "deepmimic", "deepmimic_humanoid3d_crawl"),
        ("deepmimic/humanoid3d_getup_facedown.txt", "deepmimic", "deepmimic_humanoid3d_getup_facedown"),
        ("deepmimic/humanoid3d_walk.txt", "deepmimic", "deepmimic_humanoid3d_walk"),
        ("kit-mmm/walking_medium01_motion395.xml", "mmm", "kit-mmm_walking_medium01_motion395"),
        ("kit-mmm/wave_left01.mmm2.xml", "mmm", "kit-mmm_wave_left01.mmm2"),
        ("opensim/rajagopal_walk.trc", "trc", "opensim_rajagopal_walk"),
    ]
    by = {f.relative_path: f for f in scan.motions}
    assert by["opensim/rajagopal_walk.trc"].options == {"grf": str(real_copy / "opensim" / "rajagopal_walk_grf.mot")}
    assert by["kit-mmm/wave_left01.mmm2.xml"].options == {"model": str(real_copy / "kit-mmm" / "mmm_model_winter.xml")}
    reasons = {s.relative_path: s.reason for s in scan.skipped}
    assert set(reasons) == {"PROVENANCE.md", "SHA256SUMS", "deepmimic/humanoid.urdf", "kit-mmm/mmm_model_winter.xml",
                            "opensim/rajagopal_walk_grf.mot"}
    assert reasons["kit-mmm/mmm_model_winter.xml"].startswith("MMM model (<Robot>)")
    assert reasons["opensim/rajagopal_walk_grf.mot"] == "force plates (MOT): grf= of opensim/rajagopal_walk.trc"
    assert reasons["PROVENANCE.md"].startswith("text of no supported motion format")  # it mentions <Robot> and MOT files


def test_discovery_skips_junk_and_hidden_files_and_names_files_by_content_not_name(tmp_path):
    src = shared_path("data", "real", "deepmimic", "humanoid3d_walk.txt")
    (tmp_path / "sub" / "deeper").mkdir(parents=True)
    shutil.copy(src, tmp_path / "sub" / "deeper" / "walk.bvh")  # a misleading name
    (tmp_path / "junk.bin").write_bytes(bytes(range(256)) * 4)
    (tmp_path / "empty.trc").write_bytes(b"")
    (tmp_path / ".hidden").mkdir()
    shutil.copy(src, tmp_path / ".hidden" / "walk.txt")
    scan = scan_folder(tmp_path)
    assert [(f.relative_path, f.format) for f in scan.motions] == [("sub/deeper/walk.bvh", "deepmimic")]
    reasons = {s.relative_path: s.reason for s in scan.skipped}
    assert reasons == {".hidden/": "hidden folder (not searched)", "empty.trc": "empty file",
                       "junk.bin": "binary file of no supported motion format"}


def test_a_folder_without_motions_or_no_folder_is_a_config_error(tmp_path):
    (tmp_path / "README.md").write_text("# nothing here\n")
    with pytest.raises(ConfigError, match=r"holds no motion file .* README.md: text of no supported motion format"):
        scan_folder(tmp_path)
    with pytest.raises(ConfigError, match="is not a folder"):
        scan_folder(tmp_path / "absent")


def test_global_options_go_only_to_readers_that_take_them_and_patterns_are_strict(real_copy):
    scan = scan_folder(real_copy, options={"grf_threshold_n": 30.0, "knee_contacts": False, "floor_height_m": 0.01},
                       options_by_pattern={"deepmimic/*": {"knee_contacts": True}, "*crawl*": {"knee_contacts": False}})
    by = {f.relative_path: f.options for f in scan.motions}
    assert by["opensim/rajagopal_walk.trc"]["grf_threshold_n"] == 30.0 and "knee_contacts" not in by["opensim/rajagopal_walk.trc"]
    assert "grf_threshold_n" not in by["deepmimic/humanoid3d_walk.txt"]
    assert by["deepmimic/humanoid3d_walk.txt"]["knee_contacts"] is True  # the pattern over the global option
    assert by["deepmimic/humanoid3d_crawl.txt"]["knee_contacts"] is False  # the later pattern wins
    assert all(o["floor_height_m"] == 0.01 for o in by.values())
    with pytest.raises(ConfigError, match=r"humanoid3d_walk.txt: data.options_by_pattern\['\*walk\*'\] gives option\(s\) "
                                          r"\['grf'\], which the deepmimic reader does not take; it takes \["):
        scan_folder(real_copy, options_by_pattern={"*walk*": {"grf": "x.mot"}})
    with pytest.raises(ConfigError, match=r"data.options: \['knee_contact'\] is an option of no reader"):
        scan_folder(real_copy, options={"knee_contact": True})


def test_mmm_model_option_and_a_missing_model_named_once_per_path(tmp_path):
    model = shared_path("data", "real", "kit-mmm", "mmm_model_winter.xml")
    shutil.copy(shared_path("data", "real", "kit-mmm", "wave_left01.mmm2.xml"), tmp_path / "wave.xml")
    with pytest.raises(MotionFormatError) as exc:
        list(open_motions({"source": "folder", "path": str(tmp_path)}).motions)
    msg = str(exc.value)
    assert "wave.xml" in msg and "data.skip_unreadable=true" in msg
    looked = msg[msg.index("looked at"):]
    paths = looked[looked.index("[") + 1:looked.index("]")].split(", ")
    assert len(paths) == len(set(paths)) == 3  # the named model, its name beside the file, mmm_model_winter.xml
    loaded = open_motions({"source": "folder", "path": str(tmp_path), "skip_unreadable": True})
    assert list(loaded.motions) == [] and loaded.skipped[-1].relative_path == "wave.xml"
    assert loaded.skipped[-1].reason.startswith("unreadable: ") and "reference model" in loaded.skipped[-1].reason
    motions = list(open_motions({"source": "folder", "path": str(tmp_path), "mmm_model": str(model)}).motions)
    assert len(motions) == 1 and motions[0].meta["motion_id"] == "wave" and motions[0].meta["relative_path"] == "wave.xml"


def test_motions_given_as_a_string_are_refused_and_a_folder_in_the_list_expands(tmp_path):
    _copy_real(tmp_path, "deepmimic")
    with pytest.raises(ConfigError, match="data.motions: expected a list of files or folders, got the string"):
        data_config({"source": "mine", "motions": str(tmp_path)})
    with pytest.raises(ConfigError, match="motions: expected a list of files or folders"):
        read_motions(str(tmp_path))
    motions = list(open_motions({"source": "mine", "motions": [str(tmp_path / "deepmimic")]}).motions)
    assert [m.meta["motion_id"] for m in motions] == ["humanoid3d_crawl", "humanoid3d_getup_facedown", "humanoid3d_walk"]


@pytest.mark.parametrize("data, fragment", [
    ({"source": "folder"}, "data.path"),
    ({"source": "folder", "path": "x", "skip_unreadable": "maybe"}, "data.skip_unreadable"),
    ({"source": "folder", "path": "x", "pattern_options": {}}, "Key 'pattern_options' not in 'FolderData'"),
])
def test_bad_folder_configs_are_config_errors_before_any_work(data, fragment, tmp_path):
    with pytest.raises(ConfigError, match=fragment):
        run_prepare({"data": data, **QUICK}, tmp_path / "out")
    assert not (tmp_path / "out").exists()


def test_the_folder_config_composes_with_options_and_patterns_from_the_command_line():
    from conftest import compose_app

    d = compose_app("prepare", ["data=folder", "data.path=recordings", "+data.options.floor_height_m=0.02",
                                "++data.options_by_pattern={deepmimic/*:{knee_contacts:false}}", "data.strict=true"])["data"]
    typed = data_config(d)
    assert typed.path == "recordings" and typed.options == {"floor_height_m": 0.02} and typed.strict is True
    assert typed.options_by_pattern == {"deepmimic/*": {"knee_contacts": False}} and typed.skip_unreadable is False


# ---- force plates with other column names (item 8) ------------------------------------------


def test_read_motion_takes_force_plates_with_other_column_names(tmp_path):
    trc = shared_path("data", "real", "opensim", "rajagopal_walk.trc")
    mot = shared_path("data", "real", "opensim", "rajagopal_walk_grf.mot")
    text = mot.read_text()
    renamed = tmp_path / "plates.mot"
    renamed.write_text(text.replace("ground_force_r_vy", "FP1_Fz").replace("ground_force_l_vy", "FP2_Fz")
                       .replace("ground_force_", "plate_"))
    with pytest.raises(MotionFormatError, match=r"grf_columns=\{\.\.\.\} \(read_trc, read_motion\)"):
        read_motion(trc, grf=renamed)
    got = read_motion(trc, grf=renamed, grf_columns={"RF": "FP1_Fz", "LF": "FP2_Fz"})
    ref = read_motion(trc, grf=mot)
    for limb in ("LF", "RF"):
        assert np.array_equal(got.contacts_truth[limb], ref.contacts_truth[limb]) and ref.contacts_truth[limb].any()
    # in a folder: X_grf.mot pairs by name, the columns come from a pattern
    (tmp_path / "f").mkdir()
    shutil.copy(trc, tmp_path / "f" / "walk.trc")
    shutil.copy(renamed, tmp_path / "f" / "walk_grf.mot")
    scan = scan_folder(tmp_path / "f", options_by_pattern={"walk.trc": {"grf_columns": {"RF": "FP1_Fz", "LF": "FP2_Fz"}}})
    assert scan.motions[0].options["grf"].endswith("walk_grf.mot")


# ---- the plausibility report, strict mode and the flight token class --------------------------


def test_plausibility_of_a_real_walk_and_of_the_same_walk_in_the_wrong_units():
    walk = read_motion(shared_path("data", "real", "opensim", "rajagopal_walk.trc"))
    row = measure_plausibility(walk, motion_id="walk", unsupported_share=0.0, flight_tokens=0)
    assert tuple(row) == PLAUSIBILITY_COLUMNS
    assert 1.4 < row["body_height_m"] < 1.9 and row["body_height_from"] == "measured"
    assert row["frame_rate_hz"] == pytest.approx(100.0) and row["units"] == "mm" and row["warnings"] == ""
    assert 0.0 < row["floor_offset_m"] < 0.06  # sole markers rest 2-5 cm above the floor
    inches = type(walk)(times_s=walk.times_s, points_world_m={k: v / 25.4 for k, v in walk.points_world_m.items()},
                        com_world_m=walk.com_world_m / 25.4, R_world_body=walk.R_world_body, meta=walk.meta)
    bad = measure_plausibility(inches, motion_id="inches")
    assert bad["warnings"].startswith("body_height_m = 0.0594 is below 1 (check the length units")
    crawl = measure_plausibility(read_motion(shared_path("data", "real", "deepmimic", "humanoid3d_crawl.txt")))
    assert crawl["body_height_from"] == "measured, never upright (not checked)" and crawl["warnings"] == ""
    assert plausibility_warnings({"unsupported_share": 0.8, "frame_rate_hz": 10.0}) == [
        "frame_rate_hz = 10 is below 20 (check the frame times / DataRate of the file)",
        "unsupported_share = 0.8 is above 0.5 (the contacts were lost: a treadmill, a drifting floor or wrong units)"]


def test_an_implausible_motion_is_a_warning_and_with_strict_an_error_naming_file_and_value(tmp_path):
    trc = shared_path("data", "real", "opensim", "rajagopal_walk.trc").read_text()
    (tmp_path / "rec").mkdir()
    lines = trc.splitlines(keepends=True)
    lines[2] = lines[2].replace(" mm\t", " m\t")  # a file in mm whose header says m
    (tmp_path / "rec" / "walk.trc").write_text("".join(lines))
    data = {"source": "folder", "path": str(tmp_path / "rec")}
    res = run_prepare({"data": data, **QUICK}, tmp_path / "run")
    report = pd.read_csv(tmp_path / "run" / "plausibility.csv")
    assert list(report.columns[:1]) == ["motion_id"] and "body_height_m" in report.columns
    assert report["body_height_m"][0] > 1000 and "body_height_m = 1.51e+03 is above 2.3" in report["warnings"][0]
    assert res.plausibility["warnings"][0] == report["warnings"][0]
    with pytest.raises(MotionFormatError, match=r"rec/walk.trc: implausible motion 'walk': body_height_m = 1.51e\+03 is above 2.3"):
        run_prepare({"data": {**data, "strict": True}, **QUICK}, tmp_path / "strict")


def test_table1_prints_flight_and_hands_only_rows_as_named_classes(tmp_path):
    from motionlm.corpus import PoseCorpus

    (tmp_path / "c.txt").write_text("LFRF_1 LF_1 NONE_1 RF_1\nLFRF_1 RH_1 NONE_1 NONE_2\n")
    t1 = table1(PoseCorpus.from_srilm_text(tmp_path / "c.txt"))
    md = table1_markdown(t1)
    assert "| Flight (no support) | NONE (flight) | 3 | 2 |" in md and "| Hands only | RH | 1 | 1 |" in md
    assert "NO-NE" not in md and "| 2Feet | LF-RF | 2 | 1 |" in md
    assert t1.attrs["flight_tokens"] == 3 and "Flight (no support, tokens NONE_<k>): 3 tokens" in md


def test_the_synthetic_corpus_gets_a_plausibility_report_too(tmp_path):
    res = run_prepare({"data": {"source": "synthetic", "trials_per_task": 1}, "seed": 0, **QUICK}, tmp_path)
    report = pd.read_csv(tmp_path / "plausibility.csv")
    assert len(report) == len(res.corpus) == 7 and tuple(report.columns) == PLAUSIBILITY_COLUMNS
    assert (report["body_height_from"] == "file").all() and report["body_height_m"].between(1.5, 2.0).all()
    assert (report["unsupported_share"] == 0).all() and list(pd.read_csv(tmp_path / "skipped.csv").columns) == ["relative_path", "reason"]
    # the generator's motions are plausible (its hands used to jump ~0.2 m in one frame as some
    # holds began: the report flagged beam_table_00 and handrail_table_00 until that was fixed)
    assert report["warnings"].isna().all(), report.dropna(subset=["warnings"])[["motion_id", "warnings"]]
    assert report["fastest_speed_m_s"].max() < 8.0
    assert json.loads((tmp_path / "metrics.json").read_text())["plausibility"] == {
        "motions_with_warnings": 0, "flight_tokens": 0, "skipped_files": 0}


# ---- acceptance: a copy of ../shared/data/real becomes a corpus --------------------------------


@pytest.mark.slow
def test_a_copy_of_the_real_data_becomes_a_corpus_with_data_folder_and_nothing_else(tmp_path):
    _copy_real(tmp_path / "recordings")
    run_dir = tmp_path / "run"
    proc = subprocess.run(
        [sys.executable, str(PROJECT_ROOT / "experiments" / "prepare.py"), "data=folder", "data.path=recordings",
         f"hydra.run.dir={run_dir}", "progress=false"],
        capture_output=True, text=True, timeout=300, cwd=tmp_path)  # a relative path, from the working directory
    assert proc.returncode == 0, proc.stderr[-3000:]
    index = pd.read_csv(run_dir / "motions" / "index.csv")
    assert len(index) == 6 and "opensim_rajagopal_walk" in set(index["motion_id"])
    for mid in index["motion_id"]:
        assert (run_dir / "motions" / f"{mid}.trc").stat().st_size > 0
        assert set(json.loads((run_dir / "motions" / f"{mid}.json").read_text())["contacts"]) == {"LF", "RF", "LH", "RH"}
    report = pd.read_csv(run_dir / "plausibility.csv")
    assert list(report["motion_id"]) == list(index["motion_id"]) and report["warnings"].isna().all()
    assert "opensim_rajagopal_walk" in proc.stdout and "skipped opensim/rajagopal_walk_grf.mot" in proc.stdout
    md = (run_dir / "table1.md").read_text()
    assert "| 2Feet | LF-RF |" in md and "NO-NE" not in md
    tokens = (run_dir / "corpus.txt").read_text().split()
    assert tokens and not any(t.startswith("NONE_") for t in tokens)  # none of these recordings has a flight phase
    assert (report["unsupported_share"] == 0).all()
