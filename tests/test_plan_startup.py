"""The plan app's start-up: the generated corpus cached on disk by the hash of its config and code
(used on the second run, rebuilt after a change or from a corrupt file), the plan module importing
no torch, TensorBoard or matplotlib (none at all with figure.enabled=false), and the torch-free TensorBoard writer read back by TensorBoard."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from conftest import PROJECT_ROOT
from motionlm.study import data as data_mod
from motionlm.study.data import CorpusSpec, cached_corpus_and_catalogue, corpus_cache_key

SPEC = CorpusSpec(source="synthetic", n_motions=2)


def _same(a, b) -> None:
    assert a[0].to_json() == b[0].to_json()
    assert a[1].to_dict() == b[1].to_dict()


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    cache = tmp_path_factory.mktemp("cache")
    return cache, cached_corpus_and_catalogue(SPEC, cache)


def test_second_load_reads_the_cache_not_the_generator(built, monkeypatch):
    cache, first = built
    files = list(cache.glob("corpus-*.json"))
    assert len(files) == 1 and json.loads(files[0].read_text())["key"] == corpus_cache_key(SPEC)

    def no_generator(spec):
        raise AssertionError("the generator ran although the corpus is cached")

    monkeypatch.setattr(data_mod, "load_corpus_and_catalogue", no_generator)
    _same(cached_corpus_and_catalogue(SPEC, cache), first)
    _same(cached_corpus_and_catalogue(SPEC.to_dict(), cache), first)  # a mapping names the same corpus


def test_a_change_of_config_or_code_gives_another_key(monkeypatch):
    keys = {corpus_cache_key(SPEC), corpus_cache_key(CorpusSpec(source="synthetic", n_motions=3)),
            corpus_cache_key(CorpusSpec(source="synthetic", n_motions=2, seed=1)), corpus_cache_key(CorpusSpec())}
    assert len(keys) == 4
    monkeypatch.setattr(data_mod, "CORPUS_CACHE_VERSION", data_mod.CORPUS_CACHE_VERSION + 1)
    assert corpus_cache_key(SPEC) not in keys
    monkeypatch.undo()
    monkeypatch.setattr(data_mod, "_GENERATOR_CODE", data_mod._GENERATOR_CODE[1:])  # noqa: SLF001 - the code hashed
    assert corpus_cache_key(SPEC) not in keys


def test_a_changed_spec_is_built_not_read(built, monkeypatch):
    cache, first = built
    calls = []
    real = data_mod.load_corpus_and_catalogue
    monkeypatch.setattr(data_mod, "load_corpus_and_catalogue", lambda spec: calls.append(spec) or real(spec))
    other = CorpusSpec(source="synthetic", n_motions=2, seed=1)
    got = cached_corpus_and_catalogue(other, cache)
    assert calls == [other] and got[0].to_json() != first[0].to_json()
    assert len(list(cache.glob("corpus-*.json"))) == 2


@pytest.mark.parametrize("damage", ["truncate", "other_key", "not_json"])
def test_a_corrupt_cache_is_rebuilt_with_a_warning(built, tmp_path, damage):
    cache, first = built
    src = next(p for p in cache.glob("corpus-*.json") if json.loads(p.read_text())["key"] == corpus_cache_key(SPEC))
    path = tmp_path / src.name
    text = src.read_text()
    if damage == "truncate":
        path.write_text(text[: len(text) // 2])
    elif damage == "other_key":
        obj = json.loads(text)
        obj["key"] = "0" * 64
        path.write_text(json.dumps(obj))
    else:
        path.write_bytes(b"\x00\xff garbage")
    with pytest.warns(RuntimeWarning, match="unreadable corpus cache.*rebuilding it"):
        got = cached_corpus_and_catalogue(SPEC, tmp_path)
    _same(got, first)
    assert json.loads(path.read_text())["key"] == corpus_cache_key(SPEC)  # rewritten whole


def test_no_cache_dir_and_other_sources_are_read_as_usual(tmp_path, monkeypatch):
    calls = []
    monkeypatch.setattr(data_mod, "load_corpus_and_catalogue", lambda spec: calls.append(spec) or ("c", None))
    assert cached_corpus_and_catalogue(SPEC, None) == ("c", None)
    spec = CorpusSpec(source="srilm_text", path=str(tmp_path / "x.txt"))
    assert cached_corpus_and_catalogue(spec, tmp_path) == ("c", None)
    assert calls == [SPEC, spec] and not list(tmp_path.glob("corpus-*"))


def test_the_plan_modules_import_no_torch_tensorboard_matplotlib_or_pandas():
    code = ("import sys\nimport motionlm.pipeline.plan, motionlm.pipeline.jobs, motionlm.pipeline.schema\n"
            "print(sorted(m for m in ('torch', 'tensorboard', 'matplotlib', 'pandas') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=PROJECT_ROOT)
    assert out.returncode == 0, out.stderr[-1500:]
    assert out.stdout.strip() == "[]"


def _plan_app_in_process(run_dir, overrides: list[str], epilogue: str) -> str:
    """Run experiments/plan.py task=paper_task1 (+ overrides) in a fresh interpreter, then the code
    ``epilogue`` in the same process; the last line it printed."""
    code = ("import runpy, sys\n"
            f"sys.argv = ['experiments/plan.py', 'task=paper_task1', *{overrides!r}, 'hydra.run.dir=' + sys.argv[1]]\n"
            "try:\n    runpy.run_path('experiments/plan.py', run_name='__main__')\nexcept SystemExit as e:\n"
            "    assert not e.code, e.code\n" + epilogue)
    out = subprocess.run([sys.executable, "-c", code, str(run_dir)], capture_output=True, text=True, cwd=PROJECT_ROOT)
    assert out.returncode == 0, out.stderr[-1500:]
    return out.stdout.strip().splitlines()[-1]


def test_a_whole_plan_run_imports_no_pandas_pyplot_or_torch(tmp_path):
    """The plan app end to end (compose, corpus, fit, plan, plan.png, TensorBoard): matplotlib's
    object API draws the figure (no pyplot), the translation model reads the corpus's transitions
    without pandas, and only the five schemas the plan config names are converted by Hydra."""
    last = _plan_app_in_process(
        tmp_path / "run", [],
        "from hydra.core.config_store import ConfigStore\n"
        "def walk(d):\n"
        "    for v in d.values():\n"
        "        yield from walk(v) if isinstance(v, dict) else [v]\n"
        "built = sorted(n.name for n in walk(ConfigStore.instance().repo) if getattr(n, '_built', [1]))\n"
        "print(sorted(m for m in ('pandas', 'matplotlib.pyplot', 'torch') if m in sys.modules), built)")
    loaded, built = last.split("] ", 1)
    assert loaded == "["
    assert "plan_schema.yaml" in built and "prepare_schema.yaml" not in built and "synthetic_schema.yaml" not in built
    assert (tmp_path / "run" / "plan.png").stat().st_size > 0 and (tmp_path / "run" / "metrics.json").is_file()


def test_figure_enabled_false_draws_nothing_and_imports_no_matplotlib(tmp_path):
    """figure.enabled=false: no plan.png and no matplotlib in the process; the rest of the run
    directory as usual, and TensorBoard gets the plan's hparams without the image."""
    pytest.importorskip("tensorboard")
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    last = _plan_app_in_process(tmp_path / "run", ["figure.enabled=false"],
                                "print(sorted(m for m in sys.modules if m.split('.')[0] == 'matplotlib'))")
    assert last == "[]"
    run = tmp_path / "run"
    assert not (run / "plan.png").exists()
    metrics = json.loads((run / "metrics.json").read_text())
    assert metrics["status"] == "ok" and metrics["config"]["figure"]["enabled"] is False
    assert (run / "plan.json").is_file() and (run / "plan.md").is_file()
    (ev,) = (run / "tb").glob("events.out.tfevents.*")
    acc = EventAccumulator(str(ev), size_guidance={"images": 0, "scalars": 0})
    acc.Reload()
    assert acc.Tags()["images"] == [] and "plan/score" in acc.Tags()["scalars"]


def test_event_writer_is_read_back_by_tensorboard(tmp_path):
    pytest.importorskip("tensorboard")
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator
    from tensorboard.backend.event_processing.plugin_event_multiplexer import EventMultiplexer
    from tensorboard.plugins.hparams.plugin_data_pb2 import HParamsPluginData

    from motionlm.viz.tensorboard import EventWriter, crc32c

    assert crc32c(b"123456789") == 0xE3069283  # the CRC-32C check value
    png = (b"\x89PNG\r\n\x1a\n" + b"\x00\x00\x00\rIHDR" + (3).to_bytes(4, "big") + (2).to_bytes(4, "big")
           + b"\x08\x06\x00\x00\x00" + b"\x00" * 40)
    with EventWriter(tmp_path) as w:
        w.add_png("plan/x", png)
        w.add_scalar("plan/score", -3.5, 2)
        w.add_hparams({"task": "x", "order": 3, "interp": True}, {"plan/iterations": 7.0})
    (ev,) = tmp_path.glob("events.out.tfevents.*")
    acc = EventAccumulator(str(ev), size_guidance={"images": 0, "scalars": 0})
    acc.Reload()
    (img,) = acc.Images("plan/x")
    assert (img.height, img.width, img.encoded_image_string) == (2, 3, png)
    assert [(s.step, s.value) for s in acc.Scalars("plan/score")] == [(2, -3.5)]
    assert [s.value for s in acc.Scalars("plan/iterations")] == [7.0]
    mux = EventMultiplexer()
    mux.AddRunsFromDirectory(str(tmp_path))
    mux.Reload()
    content = mux.PluginRunToTagToContent("hparams")["."]
    ssi = HParamsPluginData.FromString(content["_hparams_/session_start_info"]).session_start_info
    assert ssi.hparams["task"].string_value == "x" and ssi.hparams["order"].number_value == 3
    assert ssi.hparams["interp"].bool_value is True
    exp = HParamsPluginData.FromString(content["_hparams_/experiment"]).experiment
    assert [m.name.tag for m in exp.metric_infos] == ["plan/iterations"]
