"""Shared fixtures of the language-model planner tests."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path
from typing import Any

import pytest

from agrilogic.facts import FactSet, build_facts
from agrilogic.scene import load_scene
from agrilogic.verify import Verifier

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
HAVE_LLAMA = importlib.util.find_spec("llama_cpp") is not None
SKIP_REASON = "llama-cpp-python is not installed (pip install 'agrilogic[llm]'; see docs/llm.md)"


@pytest.fixture(scope="session")
def fig4_facts() -> FactSet:
    return build_facts(load_scene(EXAMPLES / "fig4_leaf_occlusion.json"))


@pytest.fixture(scope="session")
def fig4_plan() -> dict[str, Any]:
    return json.loads((EXAMPLES / "fig4_leaf_occlusion.plan.json").read_text())


@pytest.fixture(scope="session")
def verifier() -> Verifier:
    return Verifier()


@pytest.fixture(scope="session")
def llama_available() -> None:
    """Skip the test (with the reason) when llama-cpp-python cannot be imported."""
    if not HAVE_LLAMA:
        pytest.skip(SKIP_REASON)


@pytest.fixture(scope="session")
def embedded_backend() -> Any:
    """The real embedded Gemma 3 270M, loaded once for the whole session."""
    if not HAVE_LLAMA:
        pytest.skip(SKIP_REASON)
    from agrilogic.planners.llm.backend import LlamaCppBackend

    return LlamaCppBackend(timeout_s=120)
