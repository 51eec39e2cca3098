"""The prepare pipeline: the default corpus's acceptance bars, determinism, outputs, the Hydra app."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from motionlm.corpus import PoseCorpus
from motionlm.errors import ConfigError
from motionlm.prepare import (
    ACCEPTANCE,
    SegmentationSettings,
    build_corpus,
    corpus_summary,
    default_corpus,
    load_motions,
    segment_motions,
    table1,
    table1_markdown,
)
from motionlm.pipeline.prepare import run_prepare
from motionlm.segmentation.shapes import ShapePoseCatalogue
from motionlm.segmentation.taxonomy import PAPER_TABLE1, SUPPORT_POSES, support_limbs, token_support
from tests.conftest import PROJECT_ROOT

TINY = {"source": "synthetic", "trials_per_task": 2}  # 14 motions


@pytest.fixture(scope="session")
def default() -> tuple[PoseCorpus, ShapePoseCatalogue]:
    """The default corpus (seed 0), built once for the session (about 2 s)."""
    return default_corpus(seed=0)


@pytest.fixture(scope="session")
def tiny_run(tmp_path_factory) -> tuple[Path, object]:
    out = tmp_path_factory.mktemp("prepare_tiny")
    return out, run_prepare({"data": TINY, "seed": 3, "timeline_motion": 2}, out, progress=False)


# ---- acceptance bars of the default corpus (issue 2) ------------------------------------------


def test_default_corpus_has_140_motions_and_2000_to_3500_support_poses(default):
    corpus, _ = default
    s = corpus_summary(corpus)
    assert s["motions"] == ACCEPTANCE["motions"] == 140
    assert 2000 <= s["support_poses"] <= 3500


def test_default_corpus_has_all_twelve_families_and_nothing_else(default):
    corpus, _ = default
    supports = {token_support(t) for t in corpus.vocabulary()}
    assert supports == set(SUPPORT_POSES)


def test_default_corpus_has_60_to_200_shape_poses_and_200_to_700_transitions(default):
    corpus, catalogue = default
    s = corpus_summary(corpus)
    assert 60 <= s["shape_poses"] <= 200
    assert 200 <= s["transitions"] <= 700
    assert set(corpus.vocabulary()) <= set(catalogue.tokens_)


def test_mirrored_families_are_within_25_percent(default):
    s = corpus_summary(default[0])
    assert set(s["mirror_rel_diff"]) == {"LF/RF", "LFLH/RFRH", "LFRH/RFLH", "LFRFLH/LFRFRH", "LFLHRH/RFLHRH"}
    for pair, diff in s["mirror_rel_diff"].items():
        assert diff <= ACCEPTANCE["mirror_tolerance"], pair


def test_every_token_names_the_limbs_in_contact_at_its_interval(default):
    corpus, _ = default
    for sent in corpus.sentences[::10]:
        for a, b, tok in zip(sent.start_s, sent.end_s, sent.tokens):
            assert b > a
            assert support_limbs(token_support(tok)) & {"LF", "RF"}  # walking: a foot always supports
        assert sent.tokens[0].startswith("LFRF_") and sent.tokens[-1].startswith("LFRF_")  # standing
        assert len(set(zip(sent.tokens, sent.tokens[1:]))) >= 1
        # neighbouring support poses differ (maximal intervals)
        sups = [token_support(t) for t in sent.tokens]
        assert all(x != y for x, y in zip(sups, sups[1:]))


def test_com_translations_are_those_of_walking_poses(default):
    tr = default[0].transitions()
    assert tr["mean_m"].between(0.0, 0.8).all()
    frequent = tr[tr["count"] >= 10]
    assert 0.05 <= frequent["mean_m"].median() <= 0.4  # the paper's Table III: 0.04-0.58 m


def test_table1_sits_beside_the_papers_numbers(default):
    t1 = table1(default[0])
    rows = t1.set_index("support_pose")
    for sup, (occ, shapes) in PAPER_TABLE1.items():
        assert rows.loc[sup, "paper_occurrences"] == occ and rows.loc[sup, "paper_shape_poses"] == shapes
    total = t1[t1["group"] == "Total"].iloc[0]
    assert total["paper_occurrences"] == 2813 and total["occurrences"] == default[0].n_tokens
    md = table1_markdown(t1)
    assert "| 2Feet-2Hands | LF-RF-LH-RH |" in md and "(paper 442)" in md


# ---- determinism ----------------------------------------------------------------------------


def test_same_seed_gives_a_byte_identical_corpus_and_another_seed_a_different_one(tmp_path):
    data = dict(TINY)
    runs = {}
    for name, seed in (("a", 1), ("b", 1), ("c", 2)):
        res = run_prepare({"data": data, "seed": seed, "figures": False}, tmp_path / name, progress=False)
        runs[name] = res
    for f in ("corpus.txt", "corpus.json", "catalogue.json", "translations.csv", "table1.csv"):
        assert (tmp_path / "a" / f).read_bytes() == (tmp_path / "b" / f).read_bytes(), f
    assert (tmp_path / "a" / "corpus.txt").read_bytes() != (tmp_path / "c" / "corpus.txt").read_bytes()
    assert (tmp_path / "a" / "corpus.json").read_bytes() != (tmp_path / "c" / "corpus.json").read_bytes()


def test_default_corpus_is_deterministic(default):
    again, _ = default_corpus(seed=0)
    assert again.to_srilm_text() == default[0].to_srilm_text()
    assert json.dumps(again.to_json(), sort_keys=True) == json.dumps(default[0].to_json(), sort_keys=True)


def test_default_corpus_takes_another_size_for_learning_curves():
    corpus, catalogue = default_corpus(seed=0, n_motions=10)
    assert len(corpus) == 10
    assert [s.meta["task"] for s in corpus][:2] == ["walk", "walk"]
    assert corpus.meta["n_motions"] == 10 and catalogue.n_samples_ == corpus.n_tokens


# ---- the outputs ----------------------------------------------------------------------------


def test_run_prepare_writes_every_output(tiny_run):
    out, res = tiny_run
    for f in ("corpus.txt", "corpus.json", "catalogue.json", "translations.csv", "table1.md", "table1.csv",
              "metrics.json", "provenance.json", "catalogue.png", "timeline.png"):
        assert (out / f).stat().st_size > 0, f
    text = PoseCorpus.from_srilm_text(out / "corpus.txt")
    assert text.token_lists() == res.corpus.token_lists()
    back = PoseCorpus.from_json(out / "corpus.json")
    assert np.allclose(back[0].com_world_m, res.corpus[0].com_world_m)
    assert back[0].meta["task"] == "walk"
    cat = ShapePoseCatalogue.load(out / "catalogue.json")
    assert cat.tokens_ == res.catalogue.tokens_
    tr = pd.read_csv(out / "translations.csv")
    assert list(tr.columns) == ["origin", "destination", "count", "mean_m", "std_m", "min_m", "max_m"]
    assert tr["count"].sum() == sum(len(s) - 1 for s in res.corpus)
    t1 = pd.read_csv(out / "table1.csv")
    assert {"support_pose", "occurrences", "shape_poses", "paper_occurrences", "paper_shape_poses"} <= set(t1.columns)
    assert (out / "catalogue.png").read_bytes()[:4] == b"\x89PNG"


def test_metrics_json_records_the_corpus_figures_config_timings_and_provenance(tiny_run):
    out, res = tiny_run
    m = json.loads((out / "metrics.json").read_text())
    assert m["kind"] == "prepare" and m["status"] == "ok"
    assert m["corpus"]["motions"] == 14 and m["corpus"]["support_poses"] == res.corpus.n_tokens
    assert m["config"]["seed"] == 3 and m["config"]["data"]["trials_per_task"] == 2
    assert m["provenance"]["seed"] == 3 and "motionlm_version" in m["provenance"]
    assert {"load_s", "segment_s", "catalogue_and_tokens_s"} <= set(m["timings_s"])


def test_the_library_stages_compose_like_run_prepare():
    settings = SegmentationSettings()
    seg = segment_motions(load_motions(TINY, seed=3), settings)
    corpus, _ = build_corpus(seg, settings.new_catalogue())
    ref = run_prepare({"data": TINY, "seed": 3}, None, progress=False)
    assert corpus.token_lists() == ref.corpus.token_lists()


def test_segmentation_settings_match_the_segmentation_yaml():
    from omegaconf import OmegaConf

    from conftest import compose_app

    d = compose_app("prepare")["segmentation"]
    s = SegmentationSettings.from_dict(d)
    assert s == SegmentationSettings()
    assert s.new_catalogue().get_params() == ShapePoseCatalogue(**d["catalogue"]).get_params() == ShapePoseCatalogue().get_params()
    assert s.min_duration_s == d["support"]["min_duration_s"] == 0.05


# ---- bad input ------------------------------------------------------------------------------


@pytest.mark.parametrize("cfg, fragment", [
    ({"seed": -1}, "seed must be a non-negative integer"),
    ({"seed": "zero"}, "prepare.seed: Value 'zero' of type 'str' could not be converted to Integer"),
    ({"sead": 0}, "prepare.sead: Key 'sead' not in 'PrepareConfig'"),
    ({"export_motions": "maybe"}, "prepare.export_motions: Value 'maybe' is not a valid bool"),
    ({"timeline_motion": -2}, "timeline_motion must be a motion index"),
    ({"data": {"source": "synthetic", "trials_per_task": -1}}, "data.trials_per_task"),
    ({"data": {"source": "synthetic", "n_motions": 0}}, "data.n_motions: expected a positive integer"),
    ({"data": {"source": "kit_mmm"}}, "needs a 'motions' list"),
    ({"segmentation": {"contacts": {"feet": {"enter_distance_m": 0.2}}}}, "enter_distance_m"),
    ({"segmentation": {"support": {"min_duraton_s": 0.1}}}, "prepare.segmentation.support.min_duraton_s: Key 'min_duraton_s' not in 'SupportSettings'"),
    ({"segmentation": {"catalogue": {"method": "kmeans"}}}, "method must be 'code' or 'cluster'"),
    ({"segmentation": {"catalogue": {"n_tokens": 5}}}, "prepare.segmentation.catalogue.n_tokens: Key 'n_tokens' not in 'CatalogueParams'"),
    ({"segmentation": {"shapes": {}}}, "prepare.segmentation.shapes: Key 'shapes' not in 'SegmentationSettings'"),
])
def test_bad_prepare_config_raises_config_error_before_any_work(cfg, fragment, tmp_path):
    with pytest.raises(ConfigError) as exc:
        run_prepare({"data": TINY, **cfg}, tmp_path / "out", progress=False)
    assert fragment in str(exc.value)
    assert not (tmp_path / "out" / "metrics.json").exists()


# ---- the Hydra app --------------------------------------------------------------------------


def test_prepare_config_composes_with_synthetic_data_by_default():
    from hydra import compose, initialize_config_dir

    with initialize_config_dir(version_base="1.3", config_dir=str(PROJECT_ROOT / "conf")):
        cfg = compose(config_name="prepare", overrides=["data.trials_per_task=1"])
    assert cfg.data.source == "synthetic" and cfg.seed == 0 and cfg.segmentation.catalogue.method == "code"
    from omegaconf import OmegaConf

    plain = {k: OmegaConf.to_container(cfg[k], resolve=True) for k in ("data", "segmentation")}
    plain["seed"] = cfg.seed
    res = run_prepare({**plain, "figures": False}, None, progress=False)
    assert len(res.corpus) == 7


def test_the_hydra_app_writes_its_run_directory(tmp_path):
    run_dir = tmp_path / "run"
    proc = subprocess.run(
        [sys.executable, str(PROJECT_ROOT / "experiments" / "prepare.py"), f"hydra.run.dir={run_dir}",
         "data.trials_per_task=1", "seed=4", "progress=false"],
        capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr[-2000:]
    for f in ("corpus.txt", "corpus.json", "catalogue.json", "translations.csv", "table1.md", "table1.csv",
              "metrics.json", "catalogue.png", "timeline.png", "config.yaml", "provenance.json"):
        assert (run_dir / f).exists(), f
    assert "seed: 4" in (run_dir / "config.yaml").read_text()
    assert json.loads((run_dir / "metrics.json").read_text())["corpus"]["motions"] == 7
    assert "7 motions" in proc.stdout


# ---- the motion export and the gait analysis (issue 9) ----------------------------------------


def test_run_prepare_exports_every_motion_with_its_detected_contacts(tiny_run):
    from motionlm.motion.export import INDEX_COLUMNS
    from motionlm.motion.readers import read_motion

    out, res = tiny_run
    index = pd.read_csv(out / "motions" / "index.csv")
    assert tuple(index.columns) == INDEX_COLUMNS == ("motion_id", "task", "direction", "trc", "frame_rate_hz",
                                                      "subject_height_m")
    assert len(index) == len(res.corpus) == 14
    assert set(index["direction"]) == {"forward", "reverse"} and (index["frame_rate_hz"] == 100.0).all()
    row = index.iloc[3]
    record = json.loads((out / "motions" / f"{row['motion_id']}.json").read_text())
    assert {"motion_id", "task", "direction", "surfaces", "contacts"} <= set(record)
    assert set(record["contacts"]) == {"LF", "RF", "LH", "RH"}
    assert {"name", "kind", "shape", "height_m", "center_m", "half_extent_m", "p0_m", "p1_m", "radius_m"} <= set(record["surfaces"][0])
    # the intervals are the detector's: they bound the token intervals of the corpus sentence
    sentence = res.corpus[3]
    starts = sorted(t0 for iv in record["contacts"].values() for t0, _ in iv)
    assert sentence.start_s[0] == pytest.approx(0.0) and len(starts) >= len(sentence) // 2
    back = read_motion(out / "motions" / row["trc"])
    assert back.n_frames == len(back.times_s) and back.meta.get("layout") == "motionlm-export"


def test_run_prepare_writes_the_gait_tables_figure_and_checks(tiny_run):
    out, res = tiny_run
    per_motion = pd.read_csv(out / "gait.csv")
    assert len(per_motion) == 14 and set(per_motion["contacts_from"]) == {"truth"}
    assert {"step_length_m", "cadence_steps_per_min", "com_bob_m", "reach_beyond_frac", "bone_var_frac_max"} <= set(per_motion.columns)
    hold_rows = pd.read_csv(out / "holds.csv")
    assert len(hold_rows) > 0 and (hold_rows["reach_release"] < 1.0).all()
    md = (out / "gait.md").read_text()
    assert "## walk" in md and "Acceptance" in md
    assert (out / "gait.png").read_bytes()[:4] == b"\x89PNG"
    checks = json.loads((out / "metrics.json").read_text())["gait_acceptance"]
    assert {c["name"] for c in checks} >= {"timing twins (same task, opposite direction, same contact timing)"}
    assert res.summary["gait_acceptance"] == checks


def test_gait_contacts_use_complete_truth_and_fall_back_to_the_detector():
    from motionlm.motion.synthetic import SyntheticConfig, generate_motions
    from motionlm.prepare import gait_contacts
    from motionlm.segmentation.contacts import detect_contacts

    m = next(generate_motions(SyntheticConfig(trials_per_task=1), seed=0))
    tracks = detect_contacts(m)
    c, source = gait_contacts(m, tracks)
    assert source == "truth" and np.array_equal(c["LF"], m.contacts_truth["LF"])
    partial = type(m)(times_s=m.times_s, points_world_m=m.points_world_m, com_world_m=m.com_world_m,
                      R_world_body=m.R_world_body, surfaces=m.surfaces, contacts_truth=m.contacts_truth,
                      meta={**m.meta, "contacts_truth_valid": {}})
    c, source = gait_contacts(partial, tracks)
    assert source == "detector" and np.array_equal(c["LF"], tracks.tracks["LF"])


def test_a_missing_gait_reference_is_noted_not_fatal(tmp_path):
    res = run_prepare({"data": {"source": "synthetic", "trials_per_task": 1}, "seed": 0, "figures": False,
                       "export_motions": False,
                       "gait_references": [{"name": "nowhere", "path": str(tmp_path / "absent.xml")}]},
                      tmp_path / "run", progress=False)
    assert "nowhere: not measured" in (tmp_path / "run" / "gait.md").read_text()
    assert not (tmp_path / "run" / "motions").exists() and res.summary["motions"] == 7


@pytest.mark.parametrize("cfg, fragment", [
    ({"export_motions": "sometimes"}, "prepare.export_motions: Value 'sometimes' is not a valid bool"),
    ({"gait_references": [{"path": "x"}]}, "prepare.gait_references[0].name: Structured config of type `GaitReference` has missing mandatory value"),
])
def test_bad_export_or_reference_settings_are_config_errors(cfg, fragment, tmp_path):
    with pytest.raises(ConfigError, match=fragment.replace("[", r"\[").replace("]", r"\]")):
        run_prepare({"data": TINY, "seed": 0, **cfg}, tmp_path, progress=False)


def test_the_same_seed_exports_byte_identical_motions(tmp_path):
    cfg = {"data": {"source": "synthetic", "trials_per_task": 1}, "seed": 4, "figures": False, "gait_references": []}
    run_prepare(cfg, tmp_path / "a", progress=False)
    run_prepare(cfg, tmp_path / "b", progress=False)
    files = sorted(p.name for p in (tmp_path / "a" / "motions").iterdir())
    assert len(files) == 2 * 7 + 1
    for name in files:
        assert (tmp_path / "a" / "motions" / name).read_bytes() == (tmp_path / "b" / "motions" / name).read_bytes(), name
    assert (tmp_path / "a" / "gait.csv").read_bytes() == (tmp_path / "b" / "gait.csv").read_bytes()
