"""agrilogic/__init__.py: the public API, and what importing the package loads.

The package's ``__init__`` re-exports the values and the verifier, never a planner: ``motion/``
and ``perception/`` import ``agrilogic.scene`` (which runs the package's ``__init__``), and a
planner loaded there would be loaded into every process of the motion layer and the
scene-graph generator. Each import runs in a fresh interpreter, so what other tests imported
cannot hide a planner import.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

import agrilogic

ROOT = Path(__file__).resolve().parents[1]


def _loaded(module: str, prefix: str) -> list[str]:
    """The modules under ``prefix`` that importing ``module`` loads, in a fresh interpreter."""
    code = (f"import sys, {module}\n"
            f"print('\\n'.join(sorted(m for m in sys.modules if m == {prefix!r} or m.startswith({prefix!r} + '.'))))")
    res = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=300,
                         check=False)
    assert res.returncode == 0, res.stderr[-2000:]
    return res.stdout.split()


@pytest.mark.parametrize("module", ["agrilogic", "agrilogic.scene", "agrilogic.facts", "agrilogic.verify"])
def test_importing_the_package_or_the_scene_loads_no_planner(module: str) -> None:
    assert _loaded(module, "agrilogic.planners") == []


def test_the_probe_sees_a_planner_that_is_imported() -> None:
    assert "agrilogic.planners.rules" in _loaded("agrilogic.planners.rules", "agrilogic.planners")


def test_every_public_name_is_there() -> None:
    for name in agrilogic.__all__:
        assert getattr(agrilogic, name) is not None, name
    assert "RulePlanner" not in agrilogic.__all__  # agrilogic.planners.rules.RulePlanner
