"""LLMPlanner: output shape, log, options, and the REAL embedded model in each decoding mode."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from agrilogic.planners.llm.backend import BackendUnavailable, Generation, GenerationRequest
from agrilogic.planners.llm.planner import LLMOptions, LLMPlanner

KEYS = {"planner", "plan", "verification", "hallucination", "failure", "attempts"}
# Fact codes that a `facts` grammar makes impossible (ids / tokens outside the FACT set).
UNREACHABLE_IN_FACTS_MODE = {"unknown_target", "unknown_action_object", "evidence_unknown_object",
                             "evidence_unknown_attribute", "evidence_unknown_predicate"}


class ScriptedBackend:
    name = "scripted"

    def __init__(self, *texts: str) -> None:
        self.texts = list(texts)
        self.requests: list[GenerationRequest] = []

    def generate(self, request: GenerationRequest) -> Generation:
        self.requests.append(request)
        return Generation(self.texts.pop(0), "stop", 100, 20, 0.05)


def test_result_json_shape_and_log(fig4_facts: Any, fig4_plan: dict[str, Any],
                                   tmp_path: Path) -> None:
    log = tmp_path / "llm.jsonl"
    backend = ScriptedBackend("nope", json.dumps(fig4_plan), "nope", "nope")
    planner = LLMPlanner(LLMOptions(max_repairs=1, seed=5, log_path=str(log)), backend=backend)
    good = planner.plan(fig4_facts).to_json()
    assert set(good) >= KEYS and good["planner"] == "llm" and good["plan"] == fig4_plan
    assert good["verification"]["valid"] and good["failure"] is None and not good["hallucination"]
    assert len(good["attempts"]) == 2 and good["repairs"] == 1
    assert [r.seed for r in backend.requests] == [5, 6]
    assert all(r.grammar is None for r in backend.requests)  # free decoding
    bad = planner.plan(fig4_facts).to_json()
    assert bad["plan"] is None and bad["verification"] is None
    assert bad["failure"]["reason"].startswith("no valid plan after 2 attempt(s)")
    lines = [json.loads(line) for line in log.read_text().splitlines()]
    assert [line["plan"] for line in lines] == [fig4_plan, None]
    assert lines[0]["scene_id"] == "fig4-leaf-occlusion"


def test_keyword_options_and_shared_verifier(fig4_facts: Any, fig4_plan: dict[str, Any],
                                             verifier: Any) -> None:
    backend = ScriptedBackend(json.dumps(fig4_plan))
    planner = LLMPlanner(verifier=verifier, backend=backend, decoding="facts", max_tokens=64)
    assert planner.verifier is verifier and planner.options.max_tokens == 64
    assert planner.plan(fig4_facts).accepted
    grammar = backend.requests[0].grammar
    assert grammar is not None and '("1" | "2" | "3" | "4" | "5" | "null")' in grammar
    with pytest.raises(TypeError):
        LLMPlanner(LLMOptions(), decoding="facts")


def test_missing_model_is_a_backend_error(fig4_facts: Any, tmp_path: Path,
                                          llama_available: None) -> None:
    planner = LLMPlanner(LLMOptions(model_path=str(tmp_path / "none.gguf")))
    with pytest.raises(BackendUnavailable, match="model file not found"):
        planner.plan(fig4_facts)


@pytest.mark.parametrize("decoding", ["free", "schema", "facts", "choices"])
def test_real_embedded_model(decoding: str, embedded_backend: Any, fig4_facts: Any,
                             tmp_path: Path) -> None:
    """No mock: Gemma 3 270M plans; the run ends verified or as a clean, fully logged failure."""
    log = tmp_path / "run.jsonl"
    options = LLMOptions(decoding=decoding, max_repairs=1, max_tokens=100, log_path=str(log))
    out = LLMPlanner(options, backend=embedded_backend).plan(fig4_facts).to_json()
    if out["plan"] is not None:
        assert out["verification"]["valid"] and out["failure"] is None
    else:
        assert "\n" not in out["failure"]["reason"]
        assert out["verification"] is None or not out["verification"]["valid"]
    assert 1 <= len(out["attempts"]) <= 2
    for attempt in out["attempts"]:
        assert attempt["prompt"] and "\n1 fruit red rigid ripe\n" in attempt["prompt"]
        assert ("plan" in attempt) != ("parse_error" in attempt)
        assert attempt["generation_s"] > 0
        error = attempt.get("parse_error", "")
        if error.startswith("backend: "):  # a timeout on an overloaded machine: still logged
            assert "exceeded" in error and attempt["raw"] == ""
            continue
        assert attempt["tokens_in"] > 0 and attempt["tokens_out"] > 0
        if decoding != "free" and error:
            assert error.startswith("output over the length bound"), error
        if decoding == "facts":
            assert not {v["code"] for v in attempt["violations"]} & UNREACHABLE_IN_FACTS_MODE
        if decoding == "choices":  # the grammar admits only verified plans
            assert attempt["accepted"], attempt
    assert out["hallucination"] == any(a["hallucination"] for a in out["attempts"])
    logged = json.loads(log.read_text())
    assert logged["attempts"] == out["attempts"] and logged["llm"]["decoding"] == decoding
