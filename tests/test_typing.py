"""The package type-checks under ``mypy --strict`` (pyproject's [tool.mypy]; mypy and the stubs are
pinned in the dev extra, so a new release cannot fail this unannounced), as the house style
asks; a regression fails here with mypy's own report. It shares the repository's ``.mypy_cache`` with the
command CI runs just before the tests (the same command), so a checked tree is not checked twice
from cold; mypy re-checks whatever changed since."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("mypy")
ROOT = Path(__file__).resolve().parents[1]


def test_mypy_strict_is_clean() -> None:
    res = subprocess.run(
        [sys.executable, "-m", "mypy", "--strict", "agrilogic", "motion", "perception"],
        cwd=ROOT, capture_output=True, text=True, timeout=900, check=False,
    )
    assert res.returncode == 0, res.stdout[-4000:] + res.stderr[-2000:]
