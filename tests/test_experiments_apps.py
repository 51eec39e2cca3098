"""Miniatures of the Hydra apps sweep.py and compare.py, run as a user runs them (subprocesses),
with the basic, joblib and submitit-local launchers, on the SRILM reference corpus; and the
inputs of plan.py (motionlm.pipeline.jobs.plan_inputs), called directly."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import PROJECT_ROOT, shared_path

ngram = pytest.importorskip("motionlm.lm.ngram", reason="the n-gram engine (motionlm.lm.ngram) is not installed")
if not hasattr(ngram, "estimate"):
    pytest.skip("motionlm.lm.ngram.estimate is not available yet", allow_module_level=True)


def _app(script: str, *args: str, timeout: int = 240) -> subprocess.CompletedProcess:
    env = {**os.environ, "HYDRA_FULL_ERROR": "1", "PYTHONHASHSEED": "0"}
    proc = subprocess.run([sys.executable, f"experiments/{script}", *args], cwd=PROJECT_ROOT, env=env,
                          capture_output=True, text=True, timeout=timeout)
    assert proc.returncode == 0, f"{script} {' '.join(args)} failed:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    return proc


@pytest.fixture(scope="module")
def corpus_args() -> list[str]:
    path = shared_path("reference", "srilm", "corpora", "shapepose.txt")
    return ["corpus.source=srilm_text", f"corpus.path={path}"]


def _metrics(sweep_dir: Path) -> dict[str, dict]:
    """Job directory name (without the corpus override every job shares) -> its metrics.json."""
    return {p.parent.name.replace("corpus.source=srilm_text,", ""): json.loads(p.read_text())
            for p in sorted(sweep_dir.rglob("metrics.json"))}


def test_sweep_multirun_with_basic_launcher_then_rerun_reuses(corpus_args, tmp_path):
    args = ["-m", "model.order=2,3", "model.smoothing=wb", "cv.n_folds=2", "tensorboard=false",
            f"hydra.sweep.dir={tmp_path}", *corpus_args]
    _app("sweep.py", *args)
    first = _metrics(tmp_path)
    assert sorted(first) == ["cv.n_folds=2,model.order=2,model.smoothing=wb", "cv.n_folds=2,model.order=3,model.smoothing=wb"]
    assert all(m["status"] == "ok" and m["n_folds"] == 2 for m in first.values())
    before = {p: p.read_bytes() for p in tmp_path.rglob("metrics.json")}
    again = _app("sweep.py", *args)
    assert again.stdout.count("(reused)") == 2
    assert {p: p.read_bytes() for p in tmp_path.rglob("metrics.json")} == before


def test_sweep_records_a_failed_kn_configuration_and_goes_on(corpus_args, tmp_path):
    _app("sweep.py", "-m", "model.order=5,6", "model.smoothing=kn", "tensorboard=false",
         f"hydra.sweep.dir={tmp_path}", *corpus_args)
    m = _metrics(tmp_path)
    assert m["model.order=5,model.smoothing=kn"]["status"] == "ok"
    failed = m["model.order=6,model.smoothing=kn"]
    assert failed["status"] == "failed" and "fold 2" in failed["error"] and "EstimationError" in failed["error"]
    out = tmp_path / "cmp"
    proc = _app("compare.py", f"runs=[{tmp_path}]", f"hydra.run.dir={out}")
    assert "failed" in proc.stdout
    md = (out / "table2.md").read_text()
    row6 = next(line for line in md.splitlines() if line.startswith("| 6 |"))
    ours = row6.split("|")[2].split("(paper")[0]
    assert ours.strip() == "failed"  # not a number
    assert (out / "table2_heatmap.png").exists() and (out / "table2.tex").exists()
    assert json.loads((out / "metrics.json").read_text())["n_failed"] == 1


def test_sweep_runs_under_joblib_launcher(corpus_args, tmp_path):
    _app("sweep.py", "-m", "hydra/launcher=joblib", "hydra.launcher.n_jobs=2", "model.order=2,3",
         "model.smoothing=gt", "cv.n_folds=2", f"hydra.sweep.dir={tmp_path}", *corpus_args)
    m = _metrics(tmp_path)
    assert len(m) == 2 and all(v["status"] == "ok" for v in m.values())
    assert all((Path(p).parent / "tb").is_dir() for p in tmp_path.rglob("metrics.json"))


def test_sweep_runs_through_submitit_local_launcher(corpus_args, tmp_path):
    _app("sweep.py", "-m", "hydra/launcher=submitit_local", "hydra.launcher.timeout_min=5",
         "model.order=2,3", "model.smoothing=wb", "cv.n_folds=2", "tensorboard=false",
         f"hydra.sweep.dir={tmp_path}", *corpus_args, timeout=300)
    m = _metrics(tmp_path)
    assert len(m) == 2 and all(v["status"] == "ok" for v in m.values())
    assert (tmp_path / ".submitit").is_dir()  # the jobs went through submitit


def test_sweep_refuses_a_missing_corpus_file(tmp_path):
    env = {**os.environ}
    proc = subprocess.run([sys.executable, "experiments/sweep.py", "corpus.source=srilm_text",
                           f"corpus.path={tmp_path / 'nope.txt'}", f"hydra.run.dir={tmp_path}"],
                          cwd=PROJECT_ROOT, env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 1  # refused before any work (jobs.check_inputs), one line
    assert proc.stderr.strip().splitlines() == [
        f"configuration error: corpus.path={tmp_path / 'nope.txt'}: no such file (corpus.source=srilm_text reads "
        "an SRILM text file)"]


def test_table2_sweep_reproduces_the_srilm_reference_cross_validation(tmp_path):
    """The in-process sweep (the job of sweep.py and reproduce.py) over the SRILM reference corpus
    gives SRILM's pooled and mean-over-folds perplexities (cv/summary.txt, 4 decimals)."""
    from motionlm.corpus import PoseCorpus
    from motionlm.study.compare import scan_runs, table2
    from motionlm.study.jobs import grid, run_sweep

    ref = {}
    for line in shared_path("reference", "srilm", "cv", "summary.txt").read_text().splitlines()[1:]:
        head, _, rest = line.partition("|")
        order, smoothing, cutoffs = head.split()
        if smoothing in ("gt", "kn", "wb") and cutoffs == "default":
            ref[(int(order), smoothing)] = rest
    corpus = PoseCorpus.from_srilm_text(shared_path("reference", "srilm", "corpora", "shapepose.txt"))
    base = {"kind": "ngram", "interpolate": False, "cutoffs": "default", "unk": False}
    run_sweep(corpus, grid(base, order=[2, 3, 4, 5, 6], smoothing=["gt", "kn", "wb"]), root_dir=tmp_path,
              tensorboard=False)
    df = scan_runs([tmp_path]).set_index("label")
    tab = table2(df.reset_index())
    for (order, smoothing), rest in ref.items():
        row = df.loc[f"{order}-gram {smoothing}"]
        if "FAILED" in rest:
            assert row["status"] == "failed" and tab.status.loc[order, smoothing] == "failed"
            continue
        mean_fold, pooled = (float(x) for x in rest.split()[:2])
        assert row["pooled_ppl"] == pytest.approx(pooled, abs=5e-5)
        assert row["mean_ppl"] == pytest.approx(mean_fold, abs=5e-5)
    assert tab.best == (2, "wb")


def test_killed_sweep_rerun_reuses_finished_jobs_and_completes_the_rest(corpus_args, tmp_path):
    import signal
    import time

    args = [sys.executable, "experiments/sweep.py", "-m", "experiment=table2", f"hydra.sweep.dir={tmp_path}",
            *corpus_args]
    proc = subprocess.Popen(args, cwd=PROJECT_ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    deadline = time.monotonic() + 120
    while not list(tmp_path.rglob("metrics.json")) and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGKILL)  # the whole sweep, halfway
    proc.wait()
    finished = {p: p.read_bytes() for p in tmp_path.rglob("metrics.json")}
    assert 1 <= len(finished) < 15, f"{len(finished)} jobs finished before the kill"
    again = _app("sweep.py", "-m", "experiment=table2", f"hydra.sweep.dir={tmp_path}", *corpus_args)
    assert again.stdout.count("(reused)") == len(finished)
    assert len(list(tmp_path.rglob("metrics.json"))) == 15
    assert all(p.read_bytes() == b for p, b in finished.items())  # finished results untouched


def _plan_cfg(prepare_dir: Path, *, geometric_estimate: bool = False) -> dict:
    return {"seed": 0, "corpus": {"source": "prepare", "path": str(prepare_dir), "seed": 0},
            "model": {"kind": "ngram", "order": 5, "smoothing": "wb", "interpolate": False, "cutoffs": "default",
                      "unk": False, "arpa": None},
            "translation": {"min_count": 1, "geometric_estimate": geometric_estimate}}


def test_plan_inputs_read_the_corpus_and_catalogue_of_a_prepare_directory(tmp_path):
    from motionlm.planning import TranslationModel
    from conftest import default_corpus
    from motionlm.pipeline.jobs import plan_inputs

    corpus, catalogue = default_corpus(0)
    corpus.to_json(tmp_path / "corpus.json")
    catalogue.save(tmp_path / "catalogue.json")
    scorer, translation, cat, used = plan_inputs(_plan_cfg(tmp_path, geometric_estimate=True))
    assert used["kind"] == "ngram" and used["source"] == "fitted"
    assert sorted(cat.representatives_) == sorted(catalogue.representatives_)
    assert translation.observed_ == TranslationModel().fit(corpus).observed_
    assert translation.estimated_, "geometric_estimate=true estimates unseen transitions from the catalogue"
    assert "LFRF_1" in scorer.vocab


def test_plan_inputs_name_the_missing_corpus_file(tmp_path):
    from motionlm.errors import CorpusFormatError
    from motionlm.pipeline.jobs import plan_inputs

    with pytest.raises(CorpusFormatError, match=r"corpus\.json: cannot read PoseCorpus JSON"):
        plan_inputs(_plan_cfg(tmp_path))
    from motionlm.errors import ConfigError

    with pytest.raises(ConfigError, match="not a directory"):
        plan_inputs(_plan_cfg(tmp_path / "absent"))
