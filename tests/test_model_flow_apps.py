"""Every app launched from another working directory, and models flowing between them (its own
file, so that the test runner's file-level distribution runs it beside the other long app tests)."""

from __future__ import annotations

import json
import os

import pytest

from conftest import PROJECT_ROOT
from test_model_flow import _app


@pytest.mark.slow
def test_every_app_runs_from_another_directory_and_models_flow(tmp_path):
    """prepare (a small real-data corpus is not needed: 7 generated motions), sweep and train (tiny),
    plan from both runs, compare and a one-stage reproduce, all launched from tmp_path; runs land in
    <project>/outputs (default run dirs) or where hydra.run.dir says."""
    sweep_name = f"test_flow_{os.getpid()}"
    _app("prepare.py", "data.trials_per_task=1", "figures=false", "export_motions=false", "progress=false",
         f"hydra.run.dir={tmp_path / 'prep'}", cwd=tmp_path)
    assert (tmp_path / "prep" / "corpus.json").exists() and "gait.md" in os.listdir(tmp_path / "prep")
    try:
        _app("sweep.py", f"sweep_name={sweep_name}", "model.order=2", "cv.n_folds=2", cwd=tmp_path)
        job = PROJECT_ROOT / "outputs" / "sweep" / sweep_name / "single" / "cv.n_folds=2,model.order=2"
        assert (job / "model" / "model.json").exists()
        _app("train.py", "model.d_model=8", "model.epochs=1", "model.progress=false", "cv.n_folds=2",
             f"hydra.run.dir={tmp_path / 'train'}", cwd=tmp_path)
        for name, run, extra in (("from_sweep", job, []), ("from_train", tmp_path / "train", ["planner=beam"])):
            _app("plan.py", f"model.from_run=\"{run}\"", *extra, f"hydra.run.dir={tmp_path / name}", cwd=tmp_path)
            m = json.loads((tmp_path / name / "metrics.json").read_text())
            assert m["model"]["source"] == "run" and m["kind"] == "plan"
        done = _app("compare.py", f"runs=[{PROJECT_ROOT / 'outputs' / 'sweep' / sweep_name}]",
                    f"hydra.run.dir={tmp_path / 'cmp'}", cwd=tmp_path)
        assert "plan with it: python experiments/plan.py 'model.from_run=" in done.stdout
        _app("reproduce.py", "stages=[table1]", f"hydra.run.dir={tmp_path / 'rep'}", cwd=tmp_path)
        assert (tmp_path / "rep" / "report.md").exists()
        assert not (tmp_path / "outputs").exists() and not (tmp_path / "multirun").exists()
    finally:
        import shutil

        shutil.rmtree(PROJECT_ROOT / "outputs" / "sweep" / sweep_name, ignore_errors=True)
