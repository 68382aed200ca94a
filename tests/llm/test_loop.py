"""Algorithm 2's loop with a scripted generator that replays given outputs (real verifier)."""

from __future__ import annotations

import copy
import json
from typing import Any

import pytest

from agrilogic.errors import BackendError
from agrilogic.plan import Plan
from agrilogic.planners.llm.backend import BackendFault, BackendTimeout, Generation
from agrilogic.planners.llm.loop import parse_candidate, run_loop
from agrilogic.planners.llm.prompt import Feedback
from agrilogic.scene import scene_from_json
from agrilogic.violation import Violation


class Scripted:
    """Replays outputs in order: a str is generated text, a BackendError is raised."""

    def __init__(self, *outputs: str | Generation | BackendError) -> None:
        self.outputs = list(outputs)
        self.calls: list[tuple[str, int]] = []

    def __call__(self, prompt: str, index: int) -> Generation:
        self.calls.append((prompt, index))
        out = self.outputs.pop(0)
        if isinstance(out, BackendError):
            raise out
        if isinstance(out, Generation):
            return out
        return Generation(out, "stop", len(prompt) // 4, max(len(out) // 4, 1), 0.01)


def render(feedback: Feedback | None) -> str:
    if feedback is None:
        return "PROMPT\nJSON:"
    return "PROMPT\nRejected: " + feedback.candidate + "\n" + "\n".join(feedback.messages) + "\nJSON:"


@pytest.fixture
def check(verifier: Any, fig4_facts: Any) -> Any:
    return lambda plan: verifier.check(fig4_facts, plan)


@pytest.fixture
def outputs(fig4_plan: dict[str, Any]) -> dict[str, str]:
    hallucinated = copy.deepcopy(fig4_plan)
    hallucinated["target_id"] = 9
    hallucinated["actions"][1]["object_id"] = 9
    wrong_order = copy.deepcopy(fig4_plan)
    wrong_order["actions"].reverse()
    return {
        "hallucinated": json.dumps(hallucinated),
        "wrong_order": json.dumps(wrong_order),
        "non_json": "Sure! The robot should harvest fruit 1 after pushing leaf 2.",
        "valid": json.dumps(fig4_plan),
    }


def codes(attempt: Any) -> set[str]:
    return {v.code for v in attempt.violations if v.is_error}


def test_hallucination_wrong_order_non_json_then_valid(check: Any, outputs: dict[str, str],
                                                       fig4_plan: dict[str, Any]) -> None:
    gen = Scripted(outputs["hallucinated"], outputs["wrong_order"], outputs["non_json"],
                   outputs["valid"])
    result = run_loop(gen, render, check, max_repairs=3)
    assert result.plan == fig4_plan
    assert result.verification is not None and result.verification.valid
    assert result.failure is None
    assert result.repairs == 3 and len(result.attempts) == 4
    assert [i for _, i in gen.calls] == [0, 1, 2, 3]
    first, second, third, fourth = result.attempts
    assert first.hallucination and {"unknown_target", "unknown_action_object"} <= codes(first)
    assert not second.hallucination and "push_after_approach" in codes(second)
    assert third.plan is None and third.verification is None
    assert third.parse_error is not None and third.parse_error.startswith("not JSON")
    assert fourth.accepted and not fourth.hallucination and fourth.violations == ()
    # Trial-level flag: set because ONE attempt cited a non-FACT, though the plan is clean.
    assert result.hallucination
    prompts = [p for p, _ in gen.calls]
    assert "Rejected" not in prompts[0]
    assert '"target_id": 9' in prompts[1] and "unknown_target" in prompts[1]
    assert "push_after_approach" in prompts[2]
    assert "not JSON" in prompts[3] and "Sure! The robot" in prompts[3]


def test_budget_exhausted_is_a_failure_never_a_plan(check: Any, outputs: dict[str, str]) -> None:
    gen = Scripted(outputs["hallucinated"], outputs["wrong_order"], outputs["non_json"],
                   outputs["valid"])
    result = run_loop(gen, render, check, max_repairs=2)
    assert result.plan is None
    assert len(gen.calls) == 3 and len(gen.outputs) == 1  # the valid one was never asked for
    assert result.failure is not None and "\n" not in result.failure
    assert "3 attempt(s)" in result.failure and "not JSON" in result.failure
    assert result.hallucination
    assert result.verification is None  # the last attempt never reached the verifier


def test_failure_keeps_last_verdict(check: Any, outputs: dict[str, str]) -> None:
    result = run_loop(Scripted(outputs["wrong_order"]), render, check, max_repairs=0)
    assert result.plan is None and len(result.attempts) == 1
    assert result.verification is not None and not result.verification.valid
    assert not result.hallucination
    assert "push_after_approach" in str(result.failure)


def test_valid_first_needs_no_repair(check: Any, outputs: dict[str, str]) -> None:
    gen = Scripted(outputs["valid"], outputs["non_json"])
    result = run_loop(gen, render, check)
    assert result.plan is not None and result.repairs == 0 and len(gen.calls) == 1
    assert not result.hallucination


def test_backend_faults_are_failed_attempts(check: Any, outputs: dict[str, str]) -> None:
    truncated = Generation('{"task": "harvest", "target_id": 1, "coop', "length", 500, 16, 0.5)
    gen = Scripted(BackendTimeout("llama.cpp generation exceeded 5 s"), "   ", truncated,
                   outputs["valid"])
    result = run_loop(gen, render, check, max_repairs=3)
    assert result.plan is not None
    errors = [a.parse_error or "" for a in result.attempts[:3]]
    assert errors[0] == "backend: llama.cpp generation exceeded 5 s"
    assert errors[1].startswith("empty output")
    assert errors[2].startswith("output over the length bound: stopped after 16 tokens")
    assert result.attempts[2].tokens_in == 500 and result.attempts[2].raw == truncated.text
    assert not result.hallucination
    assert [a.parse_failure for a in result.attempts] == ["timeout", "unparsed", "length", None]


def test_every_fault_gives_one_line_failure(check: Any) -> None:
    gen = Scripted(*[BackendFault("http://x/v1/chat/completions: HTTP 500 boom")] * 4)
    result = run_loop(gen, render, check)
    assert result.plan is None and result.verification is None
    assert len(result.attempts) == 4 and all(a.raw == "" for a in result.attempts)
    assert result.failure is not None and "\n" not in result.failure and "HTTP 500" in result.failure


def test_schema_violation_from_the_verifier_is_repaired(check: Any, outputs: dict[str, str]) -> None:
    result = run_loop(Scripted("[1, 2]", outputs["valid"]), render, check)
    assert result.plan is not None and result.repairs == 1
    assert {v.category for v in result.attempts[0].violations} == {"schema"}


def test_feasibility_gate_rejects_then_accepts(check: Any, outputs: dict[str, str]) -> None:
    seen: list[Any] = []

    def gate(plan: Plan, scene: Any) -> tuple[Violation, ...]:
        assert isinstance(plan, Plan)
        seen.append(scene)
        if len(seen) == 1:
            return (Violation("feasibility", "error", "ik_failed", "step 2: no IK solution"),)
        return ()

    gen = Scripted(outputs["valid"], outputs["valid"])
    scene = scene_from_json({"scene_id": "s", "objects": []})
    result = run_loop(gen, render, check, feasibility=gate, scene=scene)
    assert result.plan is not None and result.repairs == 1
    first = result.attempts[0]
    assert not first.accepted and [v.code for v in first.violations] == ["ik_failed"]
    assert "no IK solution" in gen.calls[1][0]
    assert seen == [scene] * 2


def test_gate_not_run_on_invalid_plans_and_gate_errors_reject(check: Any,
                                                             outputs: dict[str, str]) -> None:
    calls: list[int] = []

    def gate(plan: dict[str, Any], scene: Any) -> tuple[Violation, ...]:
        calls.append(1)
        raise BackendError("motion stack crashed")

    result = run_loop(Scripted(outputs["wrong_order"], outputs["valid"]), render, check,
                      max_repairs=1, feasibility=gate, scene=scene_from_json({"scene_id": "s", "objects": []}))
    assert result.plan is None and calls == [1]
    assert [v.code for v in result.attempts[1].violations] == ["feasibility_gate_failed"]


def test_negative_budget_rejected(check: Any) -> None:
    with pytest.raises(ValueError):
        run_loop(Scripted(), render, check, max_repairs=-1)


def test_attempt_json_shape(check: Any, outputs: dict[str, str]) -> None:
    result = run_loop(Scripted(outputs["non_json"], outputs["valid"]), render, check)
    bad, good = (a.to_json() for a in result.attempts)
    common = {"prompt", "raw", "violations", "tokens_in", "tokens_out", "generation_s",
              "verification_s"}
    assert common | {"parse_error"} <= set(bad) and "plan" not in bad
    assert common | {"plan"} <= set(good) and "parse_error" not in good
    json.dumps([bad, good])


@pytest.mark.parametrize(("raw", "value", "error"), [
    ('{"a": 1}', {"a": 1}, None),
    ('  \n```json\n{"a": 1}\n```\n', {"a": 1}, None),
    ("", None, "empty output"),
    ('{"a": 1} and more', None, "not JSON: text after the JSON value"),
    ("{'a': 1}", None, "not JSON"),
])
def test_parse_candidate(raw: str, value: Any, error: str | None) -> None:
    got, why = parse_candidate(raw)
    assert got == value
    assert (why is None) if error is None else (why is not None and why.startswith(error))
