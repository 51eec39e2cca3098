"""Models flow from training to planning: a train run, a sweep job and the reproduce job save the
model fitted on the whole corpus (<run>/model/), and plan.py model.from_run=<run> plans with it.
Every app runs the same from any working directory and writes under the project's outputs/."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import PROJECT_ROOT
from motionlm.errors import ConfigError
from motionlm.pipeline.jobs import compare_runs, plan_inputs, sweep_job, train_job
from motionlm.pipeline.plan import run_plan
from motionlm.planning.task import paper_task

NGRAM = {"kind": "ngram", "order": 3, "smoothing": "wb", "interpolate": False, "cutoffs": "default", "unk": False,
         "arpa": None}
TINY_LSTM = {"kind": "lstm", "d_model": 8, "epochs": 1, "patience": 1, "progress": False, "batch_size": 32}


def _job(model: dict, **extra) -> dict:
    return {"seed": 0, "model": model, "corpus": {"source": "default"}, "cv": {"n_folds": 2}, "tensorboard": False,
            **extra}


def _plan(run_dir: Path, out: Path, *, planner=None, **model_extra) -> dict:
    scorer, translation, catalogue, used = plan_inputs({"seed": 0, "model": {"kind": "ngram", "from_run": str(run_dir),
                                                                              **model_extra},
                                                         "corpus": {}, "translation": {}})
    task = paper_task(1, representatives=catalogue.representatives_)
    return run_plan(task=task, scorer=scorer, translation=translation, planner_cfg=planner or {"strategy": "astar"},
                    run_dir=out, model_kind=used["kind"], tensorboard=False, model=used)


def test_sweep_job_saves_its_model_and_plan_uses_it(tmp_path):
    from motionlm.lm.factory import fit_scorer
    from conftest import default_corpus

    job = tmp_path / "sweep" / "model.order=3"
    sweep_job(_job(NGRAM), job, progress=lambda _: None)
    saved = json.loads((job / "model" / "model.json").read_text())
    assert saved["model"] == {"kind": "ngram", "arpa": "model.arpa", "order": 3}
    assert saved["corpus"]["source"] == "default" and saved["n_motions"] == 140
    m = _plan(job, tmp_path / "plan")
    assert m["status"] == "ok" and m["model"]["source"] == "run" and m["model"]["order"] == 3
    # the same plan as with the model fitted in memory on the same corpus
    corpus, catalogue = default_corpus(0)
    from motionlm.planning.search import plan
    from motionlm.planning.translation import TranslationModel

    direct = plan(paper_task(1, representatives=catalogue.representatives_), fit_scorer(NGRAM, corpus.token_lists()),
                  TranslationModel().fit(corpus))
    assert m["plan"]["tokens"] == list(direct.tokens)
    # a rerun reuses the job and its saved model (the file is not rewritten)
    stamp = (job / "model" / "model.arpa").stat().st_mtime_ns
    assert sweep_job(_job(NGRAM), job, progress=lambda _: None).reused
    assert (job / "model" / "model.arpa").stat().st_mtime_ns == stamp


def test_train_run_saves_a_neural_model_and_plan_uses_it(tmp_path):
    run = tmp_path / "train"
    train_job(_job(TINY_LSTM), run, progress=lambda _: None)
    saved = json.loads((run / "model" / "model.json").read_text())
    assert saved["model"] == {"kind": "lstm", "checkpoint": "model.pt"}
    m = _plan(run, tmp_path / "plan", planner={"strategy": "beam", "width": 4, "max_iterations": 400})
    assert m["model"]["kind"] == "lstm" and m["model"]["source"] == "run"
    assert m["status"] in ("ok", "failed") and (tmp_path / "plan" / "metrics.json").exists()


def test_from_run_refusals_name_the_problem(tmp_path):
    with pytest.raises(ConfigError, match="no such directory"):
        _plan(tmp_path / "absent", tmp_path / "p")
    (tmp_path / "empty").mkdir()
    with pytest.raises(ConfigError, match="no saved model there"):
        _plan(tmp_path / "empty", tmp_path / "p")
    job = tmp_path / "job"
    sweep_job(_job(NGRAM), job, progress=lambda _: None)
    with pytest.raises(ConfigError, match="fitted on the corpus"):
        plan_inputs({"seed": 0, "model": {"kind": "ngram", "from_run": str(job)},
                     "corpus": {"source": "synthetic", "n_motions": 14}, "translation": {}})
    with pytest.raises(ConfigError, match="a saved model is for planning"):
        sweep_job(_job({**NGRAM, "from_run": str(job)}), tmp_path / "other")


def test_compare_names_the_best_run_and_its_saved_model(tmp_path):
    for order in (2, 3):
        sweep_job(_job({**NGRAM, "order": order}), tmp_path / "sweep" / f"model.order={order}", progress=lambda _: None)
    out = compare_runs({"runs": [str(tmp_path / "sweep")], "value": "pooled_ppl", "paper": False, "figure": False},
                       tmp_path / "compare")
    best = json.loads((tmp_path / "compare" / "metrics.json").read_text())["best_run"]
    assert best == out.best_run and best["saved_model"] is True and best["kind"] == "ngram"
    assert Path(best["run_dir"]).name in ("model.order=2", "model.order=3")


# ---- the apps from another working directory ------------------------------------------------------

def _app(script: str, *args: str, cwd: Path, timeout: int = 600) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in ("HYDRA_FULL_ERROR", "PROJECT_ROOT")}
    done = subprocess.run([sys.executable, str(PROJECT_ROOT / "experiments" / script), *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=timeout)
    assert done.returncode == 0, done.stdout[-1500:] + done.stderr[-2500:]
    return done


def test_plan_app_from_another_directory_reads_the_shared_data_and_writes_under_outputs(tmp_path):
    out = tmp_path / "run"
    done = _app("plan.py", "model.order=2", f"hydra.run.dir={out}", cwd=tmp_path)
    assert "paper_task1: ok" in done.stdout
    cfg = (out / "config.yaml").read_text()
    assert f"root_dir: {PROJECT_ROOT}" in cfg and f"shared_dir: {PROJECT_ROOT}/../shared" in cfg
    assert not (tmp_path / "outputs").exists() and not (tmp_path / "multirun").exists()


def test_a_saved_mixture_reads_back_with_its_weights_and_components(tmp_path):
    from motionlm.lm.factory import fit_saved_model, load_saved_model
    from motionlm.lm.scoring import perplexity
    from conftest import default_corpus

    corpus, _ = default_corpus(0)
    cfg = {"kind": "mixture", "weights": {"a": 0.3, "b": 0.7},
           "components": {"a": {**NGRAM, "order": 2}, "b": {**NGRAM, "order": 4, "smoothing": "kn"}}}
    sents = corpus.token_lists()
    mix, desc = fit_saved_model(cfg, sents[:100], tmp_path / "model", record={"corpus": {"source": "default"}})
    assert desc["weights"] == {"a": 0.3, "b": 0.7} and desc["components"]["b"] == {
        "kind": "ngram", "arpa": "fit/b/model.arpa", "order": 4}
    back, record = load_saved_model(tmp_path)
    assert record["config"]["components"]["a"]["order"] == 2
    held = sents[100:]
    # ARPA files hold 7 significant digits: the read-back mixture scores within that rounding
    assert abs(perplexity(back, held).ppl - perplexity(mix, held).ppl) < 1e-4 * perplexity(mix, held).ppl


def test_every_run_directory_is_under_the_project_root():
    # no app or preset writes relative to the working directory (hydra.run.dir / sweep.dir)
    import re

    for path in sorted((PROJECT_ROOT / "conf").rglob("*.yaml")):
        for line in path.read_text(encoding="utf-8").splitlines():
            m = re.match(r"\s*dir:\s*(\S+)", line)
            if m:
                assert m.group(1).startswith("${paths.root_dir}/outputs/"), f"{path.relative_to(PROJECT_ROOT)}: {line.strip()}"
