"""notebooks/01_tour.ipynb runs top to bottom on a small configuration (nbclient)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

from conftest import PROJECT_ROOT

NEEDED = ("motionlm.prepare", "motionlm.lm.ngram", "motionlm.lm.neural", "motionlm.planning.search")


def test_tour_notebook_executes_on_a_small_configuration(tmp_path, monkeypatch):
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    missing = [m for m in NEEDED if importlib.util.find_spec(m) is None]
    if missing:
        pytest.skip(f"the tour needs {missing}, not installed yet")
    monkeypatch.setenv("MOTIONLM_TOUR_SMALL", "1")
    monkeypatch.setenv("MOTIONLM_TOUR_DIR", str(tmp_path / "tour"))
    import tempfile

    before = set(Path(tempfile.gettempdir()).glob("motionlm-tour-*"))
    nb = nbformat.read(PROJECT_ROOT / "notebooks" / "01_tour.ipynb", as_version=4)
    client = nbclient.NotebookClient(nb, timeout=300, kernel_name="python3",
                                     resources={"metadata": {"path": str(tmp_path)}})
    client.execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.get("output_type") == "error"]
    images = [o for o in outputs if "image/png" in o.get("data", {})]
    assert len(images) >= 4  # sentence lengths, the Table II heat map, neural vs n-gram, the plan
    text = "".join(o.get("text", "") for o in outputs)
    assert "Witten-Bell" in text and "ppl" in text and "SMALL" in text
    html = "".join(str(o.get("data", {}).get("text/plain", "")) for o in outputs)
    assert "lstm" in html and "transformer" in html and "mixture" in html  # the README's comparison
    assert (tmp_path / "tour" / "neural" / "mixture" / "metrics.json").exists()
    assert set(Path(tempfile.gettempdir()).glob("motionlm-tour-*")) == before  # nothing left in /tmp
