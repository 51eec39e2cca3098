"""Shared fixtures: the read-only ../shared folder beside the project, skipped with a reason where absent."""

from __future__ import annotations

from pathlib import Path

import pytest

PROJECT_ROOT = Path(__file__).resolve().parents[1]
SHARED = PROJECT_ROOT.parent / "shared"


def shared_path(*parts: str) -> Path:
    """A path under ../shared; the calling test is skipped with a clear reason if it is absent."""
    path = SHARED.joinpath(*parts)
    if not path.exists():
        pytest.skip(f"{path} is absent: tests that need the shared reference data run where ../shared sits beside the project")
    return path


@pytest.fixture(scope="session")
def shared_dir() -> Path:
    return shared_path()


@pytest.fixture(scope="session")
def real_data_dir() -> Path:
    return shared_path("data", "real")


@pytest.fixture(scope="session")
def srilm_ref_dir() -> Path:
    return shared_path("reference", "srilm")


@pytest.fixture(scope="session")
def kenlm_ref_dir() -> Path:
    return shared_path("reference", "kenlm")
