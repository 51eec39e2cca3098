"""Exit codes and valid JSON: metrics.json never holds NaN; a failed plan exits 1 with one line;
a sweep exits 0 when SRILM refuses an estimation and 1 (with a summary) on any other failure."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from conftest import PROJECT_ROOT, shared_path
from motionlm._io import atomic_write_json, json_float


def _strict_loads(text: str):
    def refuse(name: str):
        raise ValueError(f"invalid JSON constant {name}")

    return json.loads(text, parse_constant=refuse)


def _app(script: str, *args: str, timeout: int = 240) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONHASHSEED": "0"}
    env.pop("HYDRA_FULL_ERROR", None)
    return subprocess.run([sys.executable, f"experiments/{script}", *args], cwd=PROJECT_ROOT, env=env,
                          capture_output=True, text=True, timeout=timeout)


def test_atomic_write_json_writes_null_for_non_finite_floats(tmp_path):
    path = tmp_path / "m.json"
    atomic_write_json(path, {"a": math.nan, "b": [1.0, math.inf, np.float64("nan")], "c": {"d": -math.inf},
                             "e": np.array([1.5, np.nan]), "f": (np.float32(2.5), "x"), "g": 3})
    text = path.read_text()
    assert "NaN" not in text and "Infinity" not in text
    data = _strict_loads(text)
    assert data == {"a": None, "b": [1.0, None, None], "c": {"d": None}, "e": [1.5, None], "f": [2.5, "x"], "g": 3}
    assert math.isnan(json_float(data["a"])) and json_float(data["b"][0]) == 1.0
    with pytest.raises(ValueError):
        _strict_loads('{"x": NaN}')


def test_a_failed_jobs_metrics_stay_readable(tmp_path):
    from motionlm.study.compare import scan_runs

    atomic_write_json(tmp_path / "job" / "metrics.json", {
        "schema": 1, "kind": "ngram", "status": "failed", "error": "fold 0: EstimationError: zero count-of-count",
        "config": {"model.order": 6, "model.smoothing": "kn"}, "n_folds": 1, "folds_ok": 0,
        "folds": [{"fold": 0, "status": "failed", "error": "EstimationError: zero"}],
        "mean_ppl": math.nan, "std_ppl": math.nan, "mean_ppl1": math.nan, "pooled": None, "provenance": {}})
    _strict_loads((tmp_path / "job" / "metrics.json").read_text())
    df = scan_runs([tmp_path])
    assert list(df["status"]) == ["failed"] and math.isnan(df["mean_ppl"].iloc[0])


def test_a_failed_plan_exits_non_zero_with_one_line(tmp_path):
    proc = _app("plan.py", "task=paper_task1", "planner=best_first", "planner.max_iterations=3",
                f"hydra.run.dir={tmp_path}", timeout=120)
    assert proc.returncode == 1, proc.stderr[-2000:]
    lines = [ln for ln in proc.stderr.splitlines() if ln.startswith("plan failed:")]
    assert len(lines) == 1 and "budget" in lines[0], proc.stderr[-2000:]
    assert "Traceback" not in proc.stderr
    m = _strict_loads((tmp_path / "metrics.json").read_text())
    assert m["kind"] == "plan" and m["status"] == "failed" and m["reason"] == "budget" and m["error"]
    assert "mean_ppl" not in m and "folds" not in m and "pooled" not in m
    assert (tmp_path / "config.yaml").exists()


def test_a_plan_with_an_arpa_file_records_the_file_and_its_order(tmp_path):
    from motionlm.lm.factory import fit_scorer
    from conftest import default_corpus

    corpus, _ = default_corpus(0)
    arpa = tmp_path / "lm3.arpa"
    fit_scorer({"kind": "ngram", "order": 3, "smoothing": "wb"}, corpus.token_lists(), seed=0).write_arpa(arpa)
    run_dir = tmp_path / "run"
    proc = _app("plan.py", "task=paper_task1", "planner=best_first", f"model.arpa={arpa}",
                f"hydra.run.dir={run_dir}", timeout=120)
    m = _strict_loads((run_dir / "metrics.json").read_text())
    assert m["model"] == {"kind": "ngram", "source": "arpa", "arpa": str(arpa), "order": 3}, m["model"]
    assert proc.returncode == (0 if m["status"] == "ok" else 1), proc.stderr[-2000:]


@pytest.fixture(scope="module")
def corpus_path() -> Path:
    return shared_path("reference", "srilm", "corpora", "shapepose.txt")


def test_a_sweep_with_an_srilm_refusal_exits_zero(corpus_path, tmp_path):
    proc = _app("sweep.py", "-m", "model.order=6", "model.smoothing=kn", "tensorboard=false",
                f"hydra.sweep.dir={tmp_path}", "corpus.source=srilm_text", f"corpus.path={corpus_path}")
    assert proc.returncode == 0, proc.stderr[-3000:]
    (path,) = list(tmp_path.rglob("metrics.json"))
    m = _strict_loads(path.read_text())
    assert m["status"] == "failed" and "EstimationError" in m["error"]
    assert "failed (SRILM)" in proc.stderr and "0 of them not SRILM's refusal" in proc.stderr


def test_a_sweep_with_a_bad_input_file_exits_non_zero_with_a_summary(corpus_path, tmp_path):
    # the same text file read as srilm_text (fine) and as a PoseCorpus JSON (a bad input file)
    proc = _app("sweep.py", "-m", "corpus.source=srilm_text,json", "model.order=2", "model.smoothing=wb",
                "cv.n_folds=2", "tensorboard=false", f"hydra.sweep.dir={tmp_path}", f"corpus.path={corpus_path}")
    assert proc.returncode == 1, proc.stdout[-2000:] + proc.stderr[-3000:]
    jobs = {p.parent.name: _strict_loads(p.read_text()) for p in tmp_path.rglob("metrics.json")}
    ok = next(v for k, v in jobs.items() if "srilm_text" in k)
    bad = next(v for k, v in jobs.items() if "json" in k)
    assert ok["status"] == "ok"
    assert bad["status"] == "failed" and bad["failure"] == "error" and bad["error"].startswith(("CorpusFormatError", "ConfigError"))
    failed_lines = [ln for ln in proc.stderr.splitlines() if ": FAILED: " in ln]
    assert len(failed_lines) == 1 and "corpus.source=json" in failed_lines[0]
    assert "1 job(s) failed, 1 of them not SRILM's refusal" in proc.stderr


def test_a_single_sweep_job_that_fails_exits_one_with_one_line(tmp_path):
    (tmp_path / "nope.json").write_text("a b c\n")  # there, but not a PoseCorpus JSON file: found by the job
    proc = _app("sweep.py", "corpus.source=json", f"corpus.path={tmp_path / 'nope.json'}",
                "tensorboard=false", f"hydra.run.dir={tmp_path / 'run'}", timeout=120)
    assert proc.returncode == 1
    assert [ln for ln in proc.stderr.splitlines() if ln.startswith("sweep failed:")], proc.stderr[-2000:]
    assert "Traceback" not in proc.stderr
    m = _strict_loads((tmp_path / "run" / "metrics.json").read_text())
    assert m["failure"] == "error" and "nope.json" in m["error"]
    missing = _app("sweep.py", "corpus.source=srilm_text", f"corpus.path={tmp_path / 'nope.txt'}",
                   f"hydra.run.dir={tmp_path / 'run2'}", timeout=120)  # not there: refused before any work
    assert missing.returncode == 1 and "Traceback" not in missing.stderr
    assert missing.stderr.strip().splitlines()[-1].startswith("configuration error: corpus.path="), missing.stderr[-2000:]
    assert not (tmp_path / "run2" / "metrics.json").exists()


def test_a_file_that_does_not_read_ends_plan_and_train_with_one_line(tmp_path):
    bad = tmp_path / "list.json"
    bad.write_text("[1, 2, 3]")  # JSON, but not a PoseCorpus: CorpusFormatError, no AttributeError
    for app, extra in (("plan.py", ()), ("train.py", ("model.epochs=1", "cv.n_folds=2", "full_model=false"))):
        proc = _app(app, "corpus.source=json", f"corpus.path={bad}", *extra, f"hydra.run.dir={tmp_path / app}",
                    timeout=180)
        last = proc.stderr.strip().splitlines()[-1]
        assert proc.returncode == 1 and "Traceback" not in proc.stderr, proc.stderr[-2000:]
        assert "CorpusFormatError" in last and "list.json: not a motionlm.PoseCorpus JSON file" in last, last


def test_a_bad_job_in_a_plan_multirun_is_recorded_and_the_others_run(tmp_path):
    proc = _app("plan.py", "-m", "planner.cell_m=-1,0.01", "planner.max_iterations=2000",
                f"hydra.sweep.dir={tmp_path}", timeout=180)
    assert proc.returncode == 1 and "Traceback" not in proc.stderr, proc.stderr[-2000:]
    bad = _strict_loads((tmp_path / "0" / "metrics.json").read_text())
    assert bad["status"] == "failed" and bad["failure"] == "error" and "planner.cell_m" in bad["error"]
    assert _strict_loads((tmp_path / "1" / "metrics.json").read_text())["status"] == "ok"
    assert "1 job(s) failed" in proc.stderr
