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


def test_library_never_imports_hydra():
    offenders = [str(p.relative_to(ROOT)) for p in (ROOT / "motionlm").rglob("*.py")
                 if any(line.lstrip().startswith(("import hydra", "from hydra", "import omegaconf", "from omegaconf"))
                        for line in p.read_text(encoding="utf-8").splitlines())]
    assert offenders == [], f"Hydra belongs in experiments/, not the library: {offenders}"
