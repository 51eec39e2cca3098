"""The study layer: sweep jobs (CV, failures, resuming), Table II comparison, learning curve, report.

These tests drive the layer with a small stand-in model (tests/test_experiments_fakes.py) on the SRILM
reference corpus, so they specify the job runner and the tables independently of the engines.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pandas as pd
import pytest

from motionlm.corpus import PoseCorpus
from motionlm.errors import ConfigError, CorpusFormatError
from motionlm.lm.scoring import perplexity
from motionlm.study.compare import (PAPER_TABLE2, best_ngram, model_table, scan_runs, short_error, table2,
                                    write_comparison)
from motionlm.study.data import CorpusSpec, load_corpus
from motionlm.study.jobs import CVSettings, grid, job_dirname, read_finished, run_cv_job, run_sweep
from motionlm.study.learning_curve import curve_table, run_learning_curve, verdict
from motionlm.prepare import table1, table1_markdown
from motionlm.study.report import Report

from test_experiments_fakes import KN_FAILURE, fake_fit
from test_planning_fixtures import BigramScorer
from conftest import shared_path

NGRAM = {"kind": "ngram", "order": 3, "smoothing": "wb", "interpolate": False, "cutoffs": "default", "unk": False}


@pytest.fixture(scope="module")
def corpus() -> PoseCorpus:
    return PoseCorpus.from_srilm_text(shared_path("reference", "srilm", "corpora", "shapepose.txt"))


@pytest.fixture(scope="module")
def small_corpus(corpus) -> PoseCorpus:
    return corpus.subset(range(40))


class CountingFit:
    def __init__(self, fail_on_call: int | None = None):
        self.calls = 0
        self.fail_on_call = fail_on_call

    def __call__(self, cfg, train, **kw):
        self.calls += 1
        if self.fail_on_call is not None and self.calls == self.fail_on_call:
            raise KeyboardInterrupt("killed")
        return fake_fit(cfg, train, **kw)


# ---- one job ---------------------------------------------------------------------------------

def test_job_writes_per_fold_mean_and_pooled_perplexity(corpus, tmp_path):
    out = run_cv_job(corpus, NGRAM, run_dir=tmp_path / "job", fit=fake_fit, tensorboard=False)
    m = json.loads((tmp_path / "job" / "metrics.json").read_text())
    assert m == json.loads(json.dumps(out.metrics))
    assert m["status"] == "ok" and m["error"] is None and m["kind"] == "ngram"
    assert m["n_folds"] == 5 and m["folds_ok"] == 5 and len(m["folds"]) == 5
    assert all({"ppl", "ppl1", "oovs", "sentences", "words"} <= set(f) for f in m["folds"])
    # fold k holds motions i % 5 == k (the SRILM reference rule): recompute fold 2 by hand
    sents = corpus.token_lists()
    test = [s for i, s in enumerate(sents) if i % 5 == 2]
    train = [s for i, s in enumerate(sents) if i % 5 != 2]
    assert m["folds"][2]["ppl"] == pytest.approx(perplexity(BigramScorer(train, 1 / 3), test).ppl)
    assert m["pooled"]["sentences"] == len(corpus)
    assert m["mean_ppl"] == pytest.approx(sum(f["ppl"] for f in m["folds"]) / 5)
    assert m["config"]["model.order"] == 3 and m["config"]["cv.n_folds"] == 5
    assert m["config"]["corpus.n_motions"] == len(corpus)
    assert m["provenance"]["seed"] == 0


def test_failed_estimation_is_recorded_with_srilm_reason(corpus, tmp_path):
    out = run_cv_job(corpus, {**NGRAM, "smoothing": "kn", "order": 4}, run_dir=tmp_path / "kn4", fit=fake_fit,
                     tensorboard=False)
    m = json.loads((tmp_path / "kn4" / "metrics.json").read_text())
    assert out.status == "failed" and m["status"] == "failed"
    assert KN_FAILURE in m["error"] and "EstimationError" in m["error"]
    assert m["pooled"] is None and math.isnan(out.pooled_ppl)


def test_sweep_goes_on_after_a_failed_configuration(corpus, tmp_path):
    cfgs = grid(NGRAM, order=[3, 4], smoothing=["kn", "wb"])
    outs = run_sweep(corpus, cfgs, root_dir=tmp_path, fit=fake_fit, tensorboard=False)
    assert [o.status for o in outs] == ["ok", "ok", "failed", "ok"]
    assert sorted(p.parent.name for p in tmp_path.rglob("metrics.json")) == sorted(job_dirname(c) for c in cfgs)


def test_finished_job_is_reused_and_its_file_left_untouched(small_corpus, tmp_path):
    fit = CountingFit()
    run_cv_job(small_corpus, NGRAM, run_dir=tmp_path, fit=fit, tensorboard=False)
    before = (tmp_path / "metrics.json").read_bytes()
    assert fit.calls == 5
    again = run_cv_job(small_corpus, NGRAM, run_dir=tmp_path, fit=fit, tensorboard=False)
    assert again.reused and fit.calls == 5
    assert (tmp_path / "metrics.json").read_bytes() == before


def test_killed_sweep_rerun_reuses_the_finished_jobs(small_corpus, tmp_path):
    cfgs = grid(NGRAM, order=[2, 3, 4])
    with pytest.raises(KeyboardInterrupt):
        run_sweep(small_corpus, cfgs, root_dir=tmp_path, fit=CountingFit(fail_on_call=8), tensorboard=False)
    assert len(list(tmp_path.rglob("metrics.json"))) == 1  # job 2 died in its 3rd fold: no file
    fit = CountingFit()
    outs = run_sweep(small_corpus, cfgs, root_dir=tmp_path, fit=fit, tensorboard=False)
    assert [o.reused for o in outs] == [True, False, False]
    assert fit.calls == 10


def test_result_of_another_configuration_is_never_overwritten(small_corpus, tmp_path):
    run_cv_job(small_corpus, NGRAM, run_dir=tmp_path, fit=fake_fit, tensorboard=False)
    before = (tmp_path / "metrics.json").read_bytes()
    with pytest.raises(ConfigError, match=r"metrics\.json.*different configuration.*model\.order: 3 -> 5"):
        run_cv_job(small_corpus, {**NGRAM, "order": 5}, run_dir=tmp_path, fit=fake_fit, tensorboard=False)
    with pytest.raises(ConfigError, match="corpus"):
        run_cv_job(small_corpus.subset(range(30)), NGRAM, run_dir=tmp_path, fit=fake_fit, tensorboard=False)
    assert (tmp_path / "metrics.json").read_bytes() == before


def test_unreadable_metrics_file_is_reported_by_path(small_corpus, tmp_path):
    (tmp_path / "metrics.json").write_text("{ not json")
    with pytest.raises(ConfigError, match=r"metrics\.json: unreadable"):
        run_cv_job(small_corpus, NGRAM, run_dir=tmp_path, fit=fake_fit, tensorboard=False)
    (tmp_path / "metrics.json").write_text('{"a": 1}')
    with pytest.raises(ConfigError, match="needs 'status' and 'config'"):
        read_finished(tmp_path)


def test_cv_settings_reject_fewer_than_two_folds():
    with pytest.raises(ConfigError, match="n_folds must be >= 2, got 1"):
        CVSettings(n_folds=1)


def test_tensorboard_holds_hparams_and_final_metrics(small_corpus, tmp_path):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    run_cv_job(small_corpus, NGRAM, run_dir=tmp_path, fit=fake_fit, cv=CVSettings(n_folds=2))
    ea = EventAccumulator(str(tmp_path / "tb"))
    ea.Reload()
    assert "fold/ppl" in ea.Tags()["scalars"]
    assert "cv/pooled_ppl" in ea.Tags()["scalars"]
    assert ea.PluginTagToContent("hparams")  # the hparams session the HParams tab reads
    pooled = ea.Scalars("cv/pooled_ppl")[0].value
    assert pooled == pytest.approx(json.loads((tmp_path / "metrics.json").read_text())["pooled"]["ppl"], rel=1e-6)


# ---- comparison ------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def swept(corpus, tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("sweep")
    run_sweep(corpus, grid(NGRAM, order=[2, 3, 4, 5], smoothing=["gt", "kn", "wb"]), root_dir=root, fit=fake_fit,
              tensorboard=False)
    return root


def test_table2_layout_orders_by_smoothing_with_failures_marked(swept):
    tab = table2(scan_runs([swept]))
    assert list(tab.values.index) == [2, 3, 4, 5]
    assert list(tab.values.columns) == ["gt", "kn", "wb"]
    assert tab.status.loc[4, "kn"] == "failed" and tab.status.loc[5, "kn"] == "failed"
    assert tab.n_failed == 2
    md = tab.to_markdown()
    row4 = next(line for line in md.splitlines() if line.startswith("| 4 |"))
    assert row4.split("|")[3].strip() == "failed"
    assert "one of modified KneserNey discounts is negative" in md
    assert tab.to_frame().loc[5, "kn"] == "failed"
    assert r"\textit{failed}" in tab.to_latex()


def test_table2_best_cell_is_bold_everywhere(swept):
    tab = table2(scan_runs([swept]))
    assert tab.best == (5, "gt")  # fake model: ppl falls with order; ties keep the first column
    md = tab.to_markdown(paper=PAPER_TABLE2)
    assert md.count("**") == 2
    assert "| 5 | **" in md and "(paper 4.2496)" in md
    assert r"\textbf{" in tab.to_latex()
    assert tab.cell(3, "wb").endswith(f"± {tab.spread.loc[3, 'wb']:.2f}")


@pytest.mark.parametrize("significant", [True, None, False])
def test_the_heatmap_bolds_the_best_cell_only_when_the_tables_do(swept, tmp_path, monkeypatch, significant):
    """The heat map follows the tables' policy: the best cell bold and framed red unless its lead
    is shown not significant (then outlined dashed, not bold, and the title says so)."""
    import dataclasses

    from motionlm.viz import tables as viz_tables
    figs = []
    monkeypatch.setattr(viz_tables.plt, "close", figs.append)
    tab = dataclasses.replace(table2(scan_runs([swept])), best_significant=significant)
    viz_tables.table2_heatmap(tab, tmp_path / "h.png")
    ax = figs[0].axes[0]
    order, col = tab.best
    at = (list(tab.values.columns).index(col), list(tab.values.index).index(order))
    (cell,) = [t for t in ax.texts if tuple(t.get_position()) == at]
    assert (cell.get_fontweight() == "bold") == (significant is not False)
    frames = [r for r in ax.patches if r.get_edgecolor()[:3] == (1.0, 0.0, 0.0)]
    assert len(frames) == (0 if significant is False else 1)
    assert ("not significant" in ax.get_title()) == (significant is False)


def test_write_comparison_files_and_heatmap(swept, tmp_path):
    out = write_comparison(scan_runs([swept]), tmp_path)
    for key in ("runs_csv", "table2_md", "table2_csv", "table2_tex", "table2_png", "models_md"):
        assert out.files[key].exists() and out.files[key].stat().st_size > 0
    assert (tmp_path / "table2_heatmap.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    csv = pd.read_csv(tmp_path / "table2.csv", index_col="order")
    assert csv.loc[4, "kn"] == "failed" and float(csv.loc[2, "wb"]) > 1


def test_scan_runs_reads_neural_runs_beside_ngrams(swept, corpus, tmp_path):
    run_cv_job(corpus, {"kind": "lstm", "hidden_size": 8}, run_dir=tmp_path / "lstm",
               fit=lambda cfg, train, **kw: BigramScorer(train, 0.01), tensorboard=False)
    df = scan_runs([swept, tmp_path])
    assert set(df["kind"]) == {"ngram", "lstm"}
    models = model_table(df)
    assert list(models["model"]) == sorted(models["model"], key=lambda m: models.set_index("model").loc[m, "pooled_ppl"])
    assert set(models["model"]) == {"lstm", best_ngram(df)["label"]}


def test_table2_refuses_runs_on_different_corpora(swept, corpus, tmp_path):
    run_sweep(corpus.subset(range(50)), [NGRAM], root_dir=tmp_path, fit=fake_fit, tensorboard=False)
    df = scan_runs([swept, tmp_path])
    with pytest.raises(ConfigError, match="2 different corpora.*50 motions"):
        table2(df)
    sha = df[df["corpus_motions"] == 50]["corpus_sha256"].iloc[0]
    assert list(table2(df, corpus_sha256=sha[:10]).values.index) == [3]


def test_scan_of_missing_folder_and_bad_files_name_the_path(tmp_path):
    with pytest.raises(ConfigError, match="does-not-exist does not exist"):
        scan_runs([tmp_path / "does-not-exist"])
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "metrics.json").write_text("[1,")
    with pytest.raises(ConfigError, match=r"a/metrics\.json: unreadable"):
        scan_runs([tmp_path])
    (tmp_path / "a" / "metrics.json").write_text('{"kind": "plan"}')  # other apps' metrics are skipped
    assert scan_runs([tmp_path]).empty
    with pytest.raises(ConfigError, match="no n-gram runs"):
        table2(scan_runs([tmp_path]))


def test_short_error_collapses_repeated_fold_reasons():
    err = "fold 0: EstimationError: x; fold 1: EstimationError: x; fold 3: EstimationError: y"
    assert short_error(err) == "EstimationError: x (folds 0, 1); EstimationError: y (fold 3)"


# ---- corpus specs, learning curve, report ----------------------------------------------------

def test_corpus_spec_rejects_unknown_sources_and_keys(tmp_path):
    with pytest.raises(ConfigError, match="corpus.source must be one of"):
        CorpusSpec(source="wav")
    with pytest.raises(ConfigError, match="needs corpus.path"):
        CorpusSpec(source="srilm_text")
    with pytest.raises(ConfigError, match=r"corpus.size: Key 'size' not in 'CorpusSpec'"):
        CorpusSpec.from_mapping({"source": "default", "size": 3})
    with pytest.raises(CorpusFormatError, match="cannot read corpus"):
        load_corpus({"source": "srilm_text", "path": str(tmp_path / "none.txt")})


def test_learning_curve_has_one_point_per_size_and_model(corpus, tmp_path):
    models = {"ngram": NGRAM, "sharp": {"kind": "lstm"}}

    def fit(cfg, train, **kw):
        # the 'neural' stand-in is worse on small corpora and better on large ones
        return BigramScorer(train, 1.0 if cfg["kind"] == "ngram" else (3.0 if len(train) < 60 else 0.01))

    df = run_learning_curve(lambda n: corpus.subset(range(n)), [40, 140], models, root_dir=tmp_path,
                            n_folds={40: 2, 140: 5}, fit=fit, tensorboard=False)
    assert list(zip(df["n_motions"], df["model"])) == [(40, "ngram"), (40, "sharp"), (140, "ngram"), (140, "sharp")]
    assert list(df["n_folds"]) == [2, 2, 5, 5]
    assert curve_table(df).shape == (2, 2)
    assert verdict(df, baseline="ngram").startswith("sharp beats ngram from 140 motions")
    again = run_learning_curve(lambda n: corpus.subset(range(n)), [40, 140], models, root_dir=tmp_path,
                               n_folds={40: 2, 140: 5}, fit=fit, tensorboard=False)
    assert again["reused"].all() and again["pooled_ppl"].tolist() == df["pooled_ppl"].tolist()

    from motionlm.viz.tables import learning_curve_figure

    png = learning_curve_figure(df, tmp_path / "curve.png")
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_learning_curve_rejects_empty_sizes(corpus, tmp_path):
    with pytest.raises(ConfigError, match="sizes is empty"):
        run_learning_curve(lambda n: corpus, [], {"ngram": NGRAM}, root_dir=tmp_path)


def test_report_puts_paper_table1_beside_ours(tmp_path):
    from motionlm.corpus import PoseSentence

    named = PoseCorpus([PoseSentence.from_tokens(["LFRF_1", "LF_1", "LFRF_2", "RFRH_1", "LFRF_1"])] * 3)
    md = table1_markdown(table1(named))
    assert "| 2Feet | LF-RF | 9 | 2 | 662 | 14 |" in md
    assert "(paper 442)" in md
    rep = Report(tmp_path / "report.md", "Title").heading("Table I").text(md)
    (tmp_path / "fig").mkdir()
    rep.figure(tmp_path / "fig" / "a.png", "a figure").missing("Table III", "no planner")
    text = rep.write().read_text()
    assert text.startswith("# Title") and "](fig/a.png)" in text and "Not produced: Table III" in text


def test_neural_grid_runs_stay_apart_and_reruns_of_one_config_collapse(corpus, tmp_path):
    fit = lambda cfg, train, **kw: BigramScorer(train, 0.01 * cfg["d_model"])  # noqa: E731
    for d in (8, 16):
        run_cv_job(corpus, {"kind": "lstm", "d_model": d}, run_dir=tmp_path / f"d{d}", fit=fit, tensorboard=False)
    run_cv_job(corpus, {"kind": "lstm", "d_model": 8, "progress": False}, run_dir=tmp_path / "again", fit=fit,
               tensorboard=False)
    df = scan_runs([tmp_path])
    assert sorted(df["label"]) == ["lstm (again)", "lstm (d16)"]  # d8 and 'again' are one model: newest kept
