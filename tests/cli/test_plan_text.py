"""agrilogic/cli/plan_text.py: the text the CLI prints for a planner's result, a verdict, a core and a fix."""

from __future__ import annotations

import clingo

from agrilogic.cli.plan_text import core_text, fix_text, plan_text, verdict_line
from agrilogic.diagnose import Claim, MinimalCore
from agrilogic.plan import Action, Plan
from agrilogic.planners.base import (
    OUTCOME_REOBSERVE,
    BaselineTrace,
    LanguageModelExtras,
    PlannerResult,
    Replan,
    RuleExtras,
    SolvedPlan,
    SolverExtras,
    Withheld,
)
from agrilogic.verify import CheckResult
from agrilogic.violation import Violation

PLAN = Plan("harvest", 1, True, (Action("push", "secondary", 2, 0.08), Action("approach", "primary", 1)))
WARN = Violation("precondition", "warning", "rigid_occluder", "occluded by stem 3")
BLOCKED = Violation("feasibility", "error", "collision_rigid", "blocked by stem 3")


def test_a_solver_result_in_full() -> None:
    check = CheckResult(True, False, (WARN,))
    alt = SolvedPlan(Plan("harvest", 3, False, (Action("approach", "primary", 3),)), (0, 2))
    result = PlannerResult("asp", PLAN, check, extras=SolverExtras({"60": "a", "50": "b"}, (0, 1), (alt,),
                                                                   (Replan(PLAN, (BLOCKED,)),)))
    assert plan_text(result) == (
        "planner: asp\n"
        "decision: harvest target 1, cooperation yes\n"
        "  1. push     secondary  object 2  (0.080 m)\n"
        "  2. approach primary    object 1\n"
        "verification: valid (0 errors, 1 warnings)\n"
        "  [warning] rigid_occluder: occluded by stem 3\n"
        "optimisation cost (priority 60 > 50): [0, 1]\n"
        "  alternative 1: harvest target 3 (approach 3), cost [0, 2]\n"
        "  re-planned after: blocked by stem 3\n")


def test_a_rule_result_shows_its_trace_and_a_failure_its_reason() -> None:
    trace = BaselineTrace("harvest", (1, 4), (3,), (2,), True)
    text = plan_text(PlannerResult("rules", PLAN, CheckResult(True, False, ()), extras=RuleExtras(trace)))
    assert text.endswith("trace (Algorithm 1): task harvest, V* = [1, 4], V_rig = [3], V_flex = [2], c = 1\n")
    failed = PlannerResult("asp", None, None, failure="no valid plan")
    assert plan_text(failed) == "planner: asp\nno plan: no valid plan\n"
    assert "no plan: planning failed" in plan_text(PlannerResult("llm", None, None))
    withheld = PlannerResult("rules", None, None, outcome=OUTCOME_REOBSERVE,
                             withheld=Withheld(("rel(1,occluded,2)",), PLAN))
    assert "outcome: RE-OBSERVE: the decision rests on uncertain FACTs: rel(1,occluded,2)" in plan_text(withheld)


def test_an_idle_alternative_has_no_target_and_never_prints_none() -> None:
    idle = SolvedPlan(Plan("idle", None, False, ()), (1, 0))
    text = plan_text(PlannerResult("asp", PLAN, CheckResult(True, False, ()),
                                   extras=SolverExtras({"60": "a"}, (0, 1), (idle,))))
    assert "  alternative 1: idle target - (no actions), cost [1, 0]\n" in text and "None" not in text


def test_the_verdict_line() -> None:
    assert verdict_line(CheckResult(False, True, (BLOCKED, WARN))) == (
        "verification: INVALID (1 errors, 1 warnings), hallucination")


def test_core_and_fix_texts() -> None:
    assert core_text(None, True).startswith("minimal core: the plan fails its JSON Schema")
    assert core_text(None, False) == "minimal core: none (the plan's claims hold together)\n"
    core = MinimalCore((Claim("task=thin", clingo.Function("cand_task", [clingo.Function("thin")])),), (BLOCKED,))
    assert core_text(core, False).splitlines()[1:] == ["  - task=thin", "  ruled out by:",
                                                       "    collision_rigid: blocked by stem 3 ()"]
    assert fix_text(None).startswith("nearest valid plan: the plan fails its JSON Schema")
    assert fix_text({"fix": {}, "cost": 0, "diff": []}) == "nearest valid plan: the plan itself (edit cost 0)\n"
    diff = [{"field": "task", "from": "thin", "to": "harvest"}]
    assert fix_text({"fix": {}, "cost": 3, "diff": diff}) == (
        'nearest valid plan (edit cost 3):\n  task: "thin" -> "harvest"\n')


def test_a_failed_llm_decision_lists_each_attempts_first_problem() -> None:
    from agrilogic.planners.llm.loop import Attempt

    unknown = Violation("fact", "error", "unknown_target", "target_id 9 is not an object in the FACT set")
    coop = Violation("precondition", "error", "coop_without_push", "cooperation true without a push")
    wrong = Violation("precondition", "error", "target_wrong_class", "target 2 is a leaf")
    attempts = (Attempt(0, "p", "{", None, "not JSON: Expecting value", None),
                Attempt(1, "p", "{}", {}, None, CheckResult(False, True, (unknown, WARN))),
                Attempt(2, "p", "{}", {}, None, CheckResult(False, False, (wrong, coop))))
    result = PlannerResult("llm", None, CheckResult(False, False, (wrong, coop)),
                           failure="no valid plan after 2 repairs", extras=LanguageModelExtras(attempts))
    text = plan_text(result)
    assert text.endswith(
        "  attempt 1: not JSON: Expecting value\n"
        "  attempt 2: [fact/unknown_target] target_id 9 is not an object in the FACT set\n"
        "  attempt 3: [precondition/target_wrong_class] target 2 is a leaf (+1 more)\n"), text
    accepted = PlannerResult("llm", PLAN, CheckResult(True, False, ()), extras=LanguageModelExtras(attempts[:1]))
    assert "attempt" not in plan_text(accepted)
