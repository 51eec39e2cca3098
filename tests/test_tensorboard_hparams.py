"""TensorBoard's HParams view of a sweep, read back from the event files (no TensorBoard server).

What the dashboard shows is what the HParams plugin's backend serves: its /experiment answer (the
columns: the one experiment summary of the logdir, hparams that differ first, the first five shown
by default) and its /session_groups answer (the rows: one per run holding a session_start_info,
with the metric values read from that run). The tests ask the plugin's own handlers, on an
EventMultiplexer over the sweep folder, the way `tensorboard --logdir <sweep folder>` does.
"""

from __future__ import annotations

import json
import math
import random
from pathlib import Path

import pytest

pytest.importorskip("tensorboard")
pytest.importorskip("torch.utils.tensorboard")

from motionlm.corpus import PoseCorpus, PoseSentence
from motionlm.pipeline.jobs import sweep_job, tensorboard_sweep_dir
from motionlm.study.jobs import (CVSettings, grid, job_hparams, run_cv_job, run_sweep, sweep_experiment,
                                 write_sweep_hparams)

from test_experiments_fakes import fake_fit

NGRAM = {"kind": "ngram", "order": 3, "smoothing": "wb", "interpolate": False, "cutoffs": "default", "unk": False}
LSTM = {"kind": "lstm", "d_model": 16, "n_layers": 1, "dropout": 0.5, "lr": 0.01, "epochs": 3, "batch_size": 8}
METRICS = ["cv/pooled_ppl", "cv/mean_ppl"]
CV = CVSettings(n_folds=2)


@pytest.fixture(scope="module")
def corpus() -> PoseCorpus:
    rng = random.Random(0)
    words = [f"sp{i:03d}" for i in range(12)]
    return PoseCorpus([PoseSentence.from_tokens([rng.choice(words) for _ in range(rng.randint(3, 9))])
                       for _ in range(30)])


class Dashboard:
    """What TensorBoard's HParams dashboard gets for ``logdir``: the plugin backend's answers."""

    def __init__(self, logdir: Path):
        from tensorboard import context
        from tensorboard.backend.event_processing import data_provider, plugin_event_multiplexer
        from tensorboard.plugins import base_plugin
        from tensorboard.plugins.hparams import hparams_plugin

        self.mux = plugin_event_multiplexer.EventMultiplexer()
        self.mux.AddRunsFromDirectory(str(logdir))
        self.mux.Reload()
        tb = base_plugin.TBContext(logdir=str(logdir), multiplexer=self.mux,
                                   data_provider=data_provider.MultiplexerDataProvider(self.mux, str(logdir)))
        self.backend = hparams_plugin.HParamsPlugin(tb)._context
        self.ctx = context.RequestContext()

    def runs_with(self, tag: str) -> list[str]:
        return sorted(run for run, tags in self.backend.hparams_metadata(self.ctx, "").items() if tag in tags)

    def experiment(self):
        from tensorboard.plugins.hparams import api_pb2, get_experiment

        return get_experiment.Handler(self.ctx, self.backend, "", api_pb2.GetExperimentRequest()).run()

    def columns(self) -> list[str]:
        return [h.name for h in self.experiment().hparam_infos]

    def rows(self) -> dict[str, tuple[dict, dict, int]]:
        """session group name -> (hparams, metric values, status) as the table gets them."""
        from google.protobuf import json_format
        from tensorboard.plugins.hparams import api_pb2, list_session_groups

        request = api_pb2.ListSessionGroupsRequest(
            start_index=0, slice_size=1000, allowed_statuses=[api_pb2.STATUS_UNKNOWN, api_pb2.STATUS_SUCCESS,
                                                              api_pb2.STATUS_FAILURE, api_pb2.STATUS_RUNNING])
        groups = list_session_groups.Handler(self.ctx, self.backend, "", request).run().session_groups
        return {g.name: ({k: json_format.MessageToDict(v) for k, v in g.hparams.items()},
                         {m.name.tag: m.value for m in g.metric_values},
                         g.sessions[0].status) for g in groups}


def _metrics(run_dir: Path) -> dict:
    return json.loads((run_dir / "metrics.json").read_text())


@pytest.fixture(scope="module")
def swept(corpus, tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("sweep")
    run_sweep(corpus, grid(NGRAM, order=[2, 3], smoothing=["wb", "kn"]), root_dir=root, cv=CV, fit=fake_fit)
    return root


def test_a_2x2_sweep_gives_four_rows_each_with_its_hparams_and_both_metrics(swept):
    board = Dashboard(swept)
    rows = board.rows()
    assert len(rows) == 4
    jobs = {p.parent.name: _metrics(p.parent) for p in swept.glob("*/metrics.json")}
    assert sorted(rows) == sorted(f"{name}/tb" for name in jobs)
    for name, m in jobs.items():
        hparams, values, _status = rows[f"{name}/tb"]
        assert hparams["model.order"] == float(m["config"]["model.order"])
        assert hparams["model.smoothing"] == m["config"]["model.smoothing"]
        assert {"model.interpolate", "model.cutoffs", "cv.n_folds", "corpus.n_motions"} <= set(hparams)
        assert hparams["model.interpolate"] is False  # a bool stays a bool (not 0.0)
        assert not any(k.endswith("sha256") for k in hparams)
        assert values["cv/pooled_ppl"] == pytest.approx(m["pooled"]["ppl"], rel=1e-6)
        assert values["cv/mean_ppl"] == pytest.approx(m["mean_ppl"], rel=1e-6)


def test_no_session_without_hparams_and_the_folds_scalars_are_in_the_sessions_run(swept):
    from tensorboard.plugins.hparams import metadata

    board = Dashboard(swept)
    sessions = board.runs_with(metadata.SESSION_START_INFO_TAG)
    assert len(sessions) == 4
    scalars = board.mux.PluginRunToTagToContent("scalars")
    for run in board.mux.Runs():
        if run in sessions:
            assert {"fold/ppl", "cv/pooled_ppl", "cv/mean_ppl", "cv/std_ppl", "cv/folds_ok"} <= set(scalars[run])
            assert [e.step for e in board.mux.Tensors(run, "fold/ppl")] == [0, 1]
        else:  # the sweep summary's run: no scalars, no session (never an empty row)
            assert run not in scalars and run.startswith("tb/hparams_")


def test_the_sweep_summary_declares_exactly_the_varying_keys_and_the_two_metrics(swept):
    from tensorboard.plugins.hparams import api_pb2, metadata

    board = Dashboard(swept)
    assert board.runs_with(metadata.EXPERIMENT_TAG) == [f"tb/{next(swept.glob('tb/hparams_*')).name}"]
    exp = board.experiment()
    infos = {h.name: h for h in exp.hparam_infos}
    assert list(infos) == ["model.order", "model.smoothing"]  # shown by default (the first five)
    assert infos["model.order"].type == api_pb2.DATA_TYPE_FLOAT64
    assert [v.number_value for v in infos["model.order"].domain_discrete.values] == [2.0, 3.0]
    assert infos["model.smoothing"].type == api_pb2.DATA_TYPE_STRING
    assert [v.string_value for v in infos["model.smoothing"].domain_discrete.values] == ["kn", "wb"]
    assert all(h.differs for h in exp.hparam_infos)
    assert [m.name.tag for m in exp.metric_infos] == METRICS
    assert all(m.name.group == "" for m in exp.metric_infos)  # read from the session's own run


def test_rewriting_the_summary_is_idempotent_and_follows_new_jobs(swept, corpus, tmp_path):
    import shutil

    root = tmp_path / "sweep"
    shutil.copytree(swept, root)
    first = write_sweep_hparams(root)
    files = sorted(first.iterdir())
    assert write_sweep_hparams(root) == first and sorted(first.iterdir()) == files  # same jobs: untouched
    assert [p.name for p in (root / "tb").iterdir() if not p.name.startswith(".")] == [first.name]
    # a job with another value of a third key: that key becomes a column (a bool), the old summary goes
    run_sweep(corpus, [{**NGRAM, "order": 2, "interpolate": True}], root_dir=root, cv=CV, fit=fake_fit)
    summaries = [p for p in (root / "tb").iterdir() if p.name.startswith("hparams_")]
    assert len(summaries) == 1 and summaries[0] != first
    board = Dashboard(root)
    assert board.columns() == ["model.interpolate", "model.order", "model.smoothing"]
    assert len(board.rows()) == 5
    bool_info = board.experiment().hparam_infos[0]
    assert [v.bool_value for v in bool_info.domain_discrete.values] == [False, True]


def test_a_failed_job_is_a_failed_row_and_its_configuration_counts(corpus, tmp_path):
    from tensorboard.plugins.hparams import api_pb2

    run_sweep(corpus, grid(NGRAM, order=[3, 4], smoothing=["kn"]), root_dir=tmp_path, cv=CV, fit=fake_fit)
    board = Dashboard(tmp_path)
    assert board.columns() == ["model.order"]
    rows = {hp["model.order"]: (values, status) for hp, values, status in board.rows().values()}
    assert rows[3.0][1] == api_pb2.STATUS_SUCCESS and rows[3.0][0]["cv/pooled_ppl"] > 1
    assert rows[4.0][1] == api_pb2.STATUS_FAILURE and math.isnan(rows[4.0][0]["cv/pooled_ppl"])


def test_neural_settings_are_hparams_and_a_grid_over_them_shows_only_those(corpus, tmp_path):
    for d_model in (16, 32):
        for dropout in (0.3, 0.5):
            run_cv_job(corpus, {**LSTM, "d_model": d_model, "dropout": dropout},
                       run_dir=tmp_path / f"d{d_model}-p{dropout}", cv=CV, fit=fake_fit)
    hp = job_hparams(_metrics(tmp_path / "d16-p0.3"))
    assert {"model.d_model": 16.0, "model.dropout": 0.3, "model.epochs": 3.0, "model.lr": 0.01,
            "model.kind": "lstm", "cv.n_folds": 2.0, "cv.fold_seed": "none"}.items() <= hp.items()
    write_sweep_hparams(tmp_path)
    board = Dashboard(tmp_path)
    assert board.columns() == ["model.d_model", "model.dropout"]
    assert len(board.rows()) == 4 and all(set(METRICS) <= set(v) for _, v, _ in board.rows().values())


def test_an_ngram_and_lstm_sweep_declares_the_keys_only_one_kind_has():
    ngram = {"model.kind": "ngram", "model.order": 3.0, "cv.n_folds": 5.0}
    lstm = {"model.kind": "lstm", "model.d_model": 64.0, "cv.n_folds": 5.0}
    exp = sweep_experiment([ngram, lstm])
    assert [h.name for h in exp.hparam_infos] == ["model.d_model", "model.kind", "model.order"]
    assert all(h.differs for h in exp.hparam_infos)  # present in one job, absent in the other: it differs
    # one configuration: nothing differs, so every hparam is declared (TensorBoard's own fallback)
    assert [h.name for h in sweep_experiment([ngram]).hparam_infos] == sorted(ngram)
    # many numeric values: an interval (TensorBoard lists at most 9 discrete values as checkboxes)
    wide = sweep_experiment([{"model.lr": float(i)} for i in range(12)]).hparam_infos[0]
    assert wide.HasField("domain_interval") and (wide.domain_interval.min_value, wide.domain_interval.max_value) == (0, 11)


def test_a_reused_job_with_an_old_style_log_is_rewritten_as_a_session_without_experiment(corpus, tmp_path):
    from torch.utils.tensorboard import SummaryWriter
    from tensorboard.plugins.hparams import metadata

    run_cv_job(corpus, NGRAM, run_dir=tmp_path, cv=CV, fit=fake_fit, tensorboard=False)
    with SummaryWriter(str(tmp_path / "tb")) as w:  # what jobs wrote before: add_hparams with its own summary
        w.add_hparams({"model.order": 3}, {"cv/pooled_ppl": 1.0}, run_name=".")
    out = run_cv_job(corpus, NGRAM, run_dir=tmp_path, cv=CV, fit=fake_fit)
    assert out.reused
    board = Dashboard(tmp_path)
    assert board.runs_with(metadata.EXPERIMENT_TAG) == [] and board.runs_with(metadata.SESSION_START_INFO_TAG) == ["tb"]
    assert len(list((tmp_path / "tb").glob("*tfevents*"))) == 1


def test_sweep_job_keeps_the_hydra_sweep_folders_summary(corpus, tmp_path):
    corpus_file = tmp_path / "corpus.txt"
    corpus_file.write_text(corpus.to_srilm_text())
    sweep = tmp_path / "outputs" / "sweep" / "grid"
    base = {"seed": 0, "corpus": {"source": "srilm_text", "path": str(corpus_file), "seed": 0, "n_motions": None},
            "cv": {"n_folds": 2, "fold_seed": None}, "tensorboard": True, "full_model": False}  # a fake model: nothing to save
    for order in (2, 3):
        run_dir = sweep / f"model.order={order}"
        sweep_job({**base, "model": {**NGRAM, "order": order}}, run_dir, fit=fake_fit,
                  sweep_dir=tensorboard_sweep_dir(run_dir, sweep, multirun=True), progress=lambda _: None)
    assert Dashboard(sweep).columns() == ["model.order"] and len(Dashboard(sweep).rows()) == 2


def test_tensorboard_sweep_dir(tmp_path):
    sweep = tmp_path / "outputs" / "sweep" / "x"
    assert tensorboard_sweep_dir(sweep / "model.order=2", sweep, multirun=True) == sweep.resolve()
    assert tensorboard_sweep_dir(sweep / "single" / "model.order=2", sweep, multirun=False) == sweep.resolve()
    assert tensorboard_sweep_dir(tmp_path / "outputs" / "2026-01-01" / "10-00-00", tmp_path / "multirun" / "t",
                                 multirun=False) is None
    assert tensorboard_sweep_dir(sweep / "a", None, multirun=True) is None


def test_concurrent_rewrites_leave_one_whole_summary(corpus, tmp_path):
    import multiprocessing

    if "fork" not in multiprocessing.get_all_start_methods():
        pytest.skip("needs the fork start method")
    for order in (2, 3):
        for smoothing in ("wb", "kn"):
            run_cv_job(corpus, {**NGRAM, "order": order, "smoothing": smoothing},
                       run_dir=tmp_path / f"o{order}{smoothing}", cv=CV, fit=fake_fit)
    with multiprocessing.get_context("fork").Pool(4) as pool:  # four jobs finishing at once (joblib, SLURM)
        written = pool.map(write_sweep_hparams, [tmp_path] * 8)
    assert len(set(written)) == 1
    assert [p.name for p in (tmp_path / "tb").iterdir() if not p.name.startswith(".")] == [written[0].name]
    assert not list((tmp_path / "tb").glob(".tmp-*"))
    assert Dashboard(tmp_path).columns() == ["model.order", "model.smoothing"]


# ---- the Hydra apps, as a user runs them ------------------------------------------------------------
def _app(script: str, *args: str, cwd: Path) -> None:
    import os
    import subprocess
    import sys

    from conftest import PROJECT_ROOT

    env = {**os.environ, "HYDRA_FULL_ERROR": "1", "PYTHONHASHSEED": "0"}
    proc = subprocess.run([sys.executable, str(PROJECT_ROOT / "experiments" / script), *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, f"{script} failed:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"


def test_sweep_app_multirun_with_joblib_has_one_row_per_job_and_the_varying_columns(corpus, tmp_path):
    ngram = pytest.importorskip("motionlm.lm.ngram", reason="the n-gram engine is not installed")
    if not hasattr(ngram, "estimate"):
        pytest.skip("motionlm.lm.ngram.estimate is not available")
    text = tmp_path / "corpus.txt"
    text.write_text(corpus.to_srilm_text())
    sweep = tmp_path / "sweep"
    _app("sweep.py", "-m", "model.order=2,3", "model.smoothing=wb,gt", "cv.n_folds=2", "corpus.source=srilm_text",
         f"corpus.path={text}", f"hydra.sweep.dir={sweep}", "hydra/launcher=joblib", "hydra.launcher.n_jobs=2",
         cwd=tmp_path)
    board = Dashboard(sweep)
    assert board.columns() == ["model.order", "model.smoothing"]
    rows = board.rows()
    assert len(rows) == 4 and all(set(METRICS) <= set(values) for _, values, _ in rows.values())


def test_train_app_multirun_has_one_row_per_configuration(corpus, tmp_path):
    pytest.importorskip("torch")
    text = tmp_path / "corpus.txt"
    text.write_text(corpus.to_srilm_text())
    sweep = tmp_path / "multirun"
    _app("train.py", "-m", "model=lstm", "model.d_model=8,16", "cv.n_folds=2", "model.epochs=1", "model.progress=false",
         "corpus.source=srilm_text", f"corpus.path={text}", f"hydra.sweep.dir={sweep}", cwd=tmp_path)
    board = Dashboard(sweep)
    assert board.columns() == ["model.d_model"]
    rows = board.rows()  # the folds' training runs (fold<k>/tb) are scalars only, not rows
    assert sorted(rows) == ["0/tb", "1/tb"]
    assert sorted(hp["model.d_model"] for hp, _, _ in rows.values()) == [8.0, 16.0]
    assert all(set(METRICS) <= set(values) for _, values, _ in rows.values())
