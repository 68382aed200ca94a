"""agrilogic.eval.trial.planning: the LLM planner's attempts in a trial record, with a scripted backend (no model)."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
pytest.importorskip("mujoco")

from agrilogic.eval.records.log import record_from_json, record_validator  # noqa: E402
from agrilogic.eval.trial import planning as trial_plan  # noqa: E402
from agrilogic.eval.trial.resources import Modules  # noqa: E402
from agrilogic.eval.trial.run import run_trial  # noqa: E402
from agrilogic.eval.trial.spec import PlannerSpec, TrialConfig, TrialSpec  # noqa: E402
from agrilogic.facts import build_facts  # noqa: E402
from agrilogic.planners.llm.backend import BackendFault, BackendTimeout, Generation  # noqa: E402
from agrilogic.planners.rules import RulePlanner  # noqa: E402
from agrilogic.scene import load_scene  # noqa: E402
from agrilogic.solver.ruleset import RuleSet  # noqa: E402
from agrilogic.verify import Verifier  # noqa: E402

ROOT = Path(__file__).resolve().parents[3]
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



class FailingBackend:
    """Every attempt fails in the backend with ``error``."""

    name = "failing"

    def __init__(self, error: Exception) -> None:
        self.error = error

    def generate(self, request: Any) -> Generation:
        raise self.error


@pytest.mark.parametrize(("error", "stage"), [
    (BackendTimeout("llama.cpp generation exceeded 5 s"), "timeout"),
    (BackendTimeout("http://x/v1: no complete answer within 5 s"), "timeout"),
    # a fault whose text happens to say "exceeded" is no timeout: the stage is the attempt's typed kind
    (BackendFault("the answer exceeded the 4 MB response bound"), "parse"),
])
def test_the_failure_stage_is_the_attempts_typed_kind(monkeypatch: pytest.MonkeyPatch, error: Exception,
                                                     stage: str) -> None:
    monkeypatch.setattr(trial_plan, "llm_backend", lambda options: FailingBackend(error))
    rules = RuleSet.load()
    facts = build_facts(load_scene(ROOT / "examples" / "fig4_leaf_occlusion.json"))
    d = trial_plan.plan_trial(PlannerSpec("llm", "free", {"max_repairs": 0}), "off", 5, facts, rules,
                              Verifier(rules), None, Modules())
    assert d.plan is None and d.failure is not None and d.failure.stage == stage
    assert d.attempts_json()[0]["parse"]["error"].startswith("backend: ")


def test_the_rule_planner_reuses_the_trials_baseline(monkeypatch: pytest.MonkeyPatch) -> None:
    rules = RuleSet.load()
    facts = build_facts(load_scene(ROOT / "examples" / "fig4_leaf_occlusion.json"))
    baseline = RulePlanner(rules, Verifier(rules)).decide(facts)
    solved: list[object] = []
    monkeypatch.setattr(RulePlanner, "decide", lambda self, f: solved.append(f))  # must not be called
    d = trial_plan.plan_trial(PlannerSpec("rules"), "off", 5, facts, rules, Verifier(rules), None, Modules(),
                              baseline)
    assert not solved and d.plan == baseline[1] and d.extra == {"trace": baseline[0].to_json()}
    assert [v.code for v in d.attempts[0].violations] == [v.code for v in d.final.violations]  # type: ignore[union-attr]
