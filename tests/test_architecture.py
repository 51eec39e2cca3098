"""The stages import upstream only (motion -> segmentation -> corpus -> viz -> prepare -> lm -> planning ->
study) and no module imports in a cycle, checked by import-linter (the contracts in pyproject.toml)."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_layers_contract_holds():
    exe = shutil.which("lint-imports", path=str(Path(sys.executable).parent)) or shutil.which("lint-imports")
    if exe is None:
        pytest.skip("import-linter is not installed (pip install -e '.[test]')")
    out = subprocess.run([exe, str(ROOT / "pyproject.toml")], cwd=ROOT, capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr


def _importers(prefixes: tuple[str, ...]) -> list[str]:
    return sorted(str(p.relative_to(ROOT)) for p in (ROOT / "motionlm").rglob("*.py")
                  if any(line.lstrip().startswith(prefixes) for line in p.read_text(encoding="utf-8").splitlines()))


def test_hydra_stays_in_the_apps_layer_and_omegaconf_in_the_one_typed_checker():
    # Hydra (the ConfigStore) only in motionlm/pipeline, beside experiments/; OmegaConf also in
    # motionlm/_config.py, the one checker that builds the library's dataclasses from mappings
    hydra = [p for p in _importers(("import hydra", "from hydra")) if not p.startswith("motionlm/pipeline/")]
    assert hydra == [], f"Hydra belongs in experiments/ and motionlm/pipeline/, not the library: {hydra}"
    omegaconf = [p for p in _importers(("import omegaconf", "from omegaconf"))
                 if not p.startswith("motionlm/pipeline/") and p != "motionlm/_config.py"]
    assert omegaconf == [], f"OmegaConf is used through motionlm._config only: {omegaconf}"


def test_the_ngram_command_lines_answer_help_without_loading_numpy():
    # the usage paths import nothing heavy: motionlm.lm.ngram's names load on first use (PEP 562)
    code = ("import sys\nfrom motionlm.lm.ngram.cli import ngram_count_main, ngram_main\n"
            "assert ngram_main(['-help']) == 0 and ngram_count_main(['-help']) == 0\n"
            "print(sorted(m for m in ('numpy', 'pandas', 'torch') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 0, out.stderr[-1500:]
    assert out.stdout.strip() == "[]"
    # nor re, enum or functools (10-25 ms of a 20-70 ms start): seen without site (-S), whose .pth
    # files (an editable install's finder) import them before any motionlm code runs
    code = (f"import sys\nsys.path.insert(0, {str(ROOT)!r})\nfrom motionlm.lm.ngram.cli import ngram_count_main, ngram_main\n"
            "assert ngram_main(['-help']) == 0 and ngram_count_main(['-help']) == 0\n"
            "print(sorted(m for m in ('re', 'enum', 'functools', 'numpy') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-S", "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 0, out.stderr[-1500:]
    assert out.stdout.strip() == "[]"
    from motionlm.lm.ngram import NgramLM, estimate  # the lazy names still import as before

    assert NgramLM.__name__ == "NgramLM" and callable(estimate)
