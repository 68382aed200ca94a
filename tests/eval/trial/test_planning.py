"""agrilogic.eval.trial.planning: the LLM planner's attempts in a trial record, with a scripted backend (no model)."""

from __future__ import annotations

import json
import os
from typing import Any

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
pytest.importorskip("mujoco")

from agrilogic.eval.records.log import record_from_json, record_validator  # noqa: E402
from agrilogic.eval.trial import planning as trial_plan  # noqa: E402
from agrilogic.eval.trial.run import run_trial  # noqa: E402
from agrilogic.eval.trial.spec import PlannerSpec, TrialConfig, TrialSpec  # noqa: E402
from agrilogic.planners.llm.backend import Generation  # noqa: E402

SMALL = {"width": 160, "height": 90}
PROXY_GT = TrialConfig(perception="gt", arms="proxy", **SMALL)


def spec(scenario: str, index: int = 0, seed: int = 7) -> TrialSpec:
    return TrialSpec(index, f"t{index:04d}", seed, scenario)


class ScriptedBackend:
    """Answers the attempts in order: not JSON, a hallucinated target, then the rule plan."""

    name = "scripted"

    def __init__(self, answers: list[str]) -> None:
        self.answers = answers
        self.prompts: list[str] = []

    def generate(self, request: Any) -> Generation:
        self.prompts.append(request.prompt)
        text = self.answers[min(len(self.prompts) - 1, len(self.answers) - 1)]
        return Generation(text, "stop", len(request.prompt) // 4, len(text) // 4, 0.001)


def test_llm_attempts_are_logged_with_prompts_repairs_and_hallucination(monkeypatch: pytest.MonkeyPatch) -> None:
    (ref,) = run_trial(spec("ripe_free", seed=5), PROXY_GT, [PlannerSpec("rules")])
    good = json.dumps(ref["plan"])
    bad = json.dumps({**ref["plan"], "target_id": 999,
                      "actions": [{"primitive": "approach", "arm": "primary", "object_id": 999}]})
    backend = ScriptedBackend(["I think the robot should harvest.", bad, good])
    monkeypatch.setattr(trial_plan, "llm_backend", lambda options: backend)
    (r,) = run_trial(spec("ripe_free", seed=5), PROXY_GT, [PlannerSpec("llm", "free", {"max_repairs": 3})])
    record_validator()(r)
    assert r["trial_id"] == "t0000-llm-free" and r["config"]["decoding"] == "free"
    assert [a["kind"] for a in r["attempts"]] == ["generate", "repair", "repair"]
    first, second, third = r["attempts"]
    assert not first["parse"]["ok"] and "not JSON" in first["parse"]["error"] and first["repair"]
    assert second["parse"]["ok"] and second["hallucinated"] and second["violations"]
    assert third["parse"]["ok"] and not third["violations"] and third["repair"] is None
    assert all(a["prompt"] for a in r["attempts"]) and first["raw"].startswith("I think")
    assert r["plan"] == ref["plan"] and r["failure"] is None
    assert r["flags"]["hallucination"] is True and r["flags"]["psr"] and r["flags"]["cas"]
    assert {"plan", "repair", "verify"} <= set(r["timing"]["modules"])
    assert r["timing"]["modules"]["repair"]["calls"] == 2
    assert record_from_json(r).hallucination


def test_llm_planning_failure_is_an_invalid_plan_abort(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(trial_plan, "llm_backend", lambda options: ScriptedBackend(["{"]))
    (r,) = run_trial(spec("ripe_free", seed=5), PROXY_GT, [PlannerSpec("llm", "schema", {"max_repairs": 1})])
    assert r["plan"] is None and r["failure"]["stage"] == "parse"
    assert r["execution"] == {"executed": False, "success": False, "abort_reason": "invalid_plan",
                              "exec_time_s": None, "effect": None, "safety_events": []}
    assert r["flags"] == {"psr": False, "fne": False, "cas": False, "hallucination": False}
    t = record_from_json(r)
    assert t.task_pred is None and t.abort_reason == "invalid_plan"

