"""agrilogic/planners/base.py: the typed planner result and the JSON it writes (key order pinned:
campaign logs and golden files read it)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

from agrilogic.facts import build_facts
from agrilogic.plan import Action, Plan
from agrilogic.planners.asp import AspPlanner
from agrilogic.planners.base import (
    OUTCOME_PLAN,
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
from agrilogic.planners.rules import RulePlanner
from agrilogic.scene import load_scene
from agrilogic.solver.ruleset import RuleSet
from agrilogic.verify import CheckResult
from agrilogic.violation import Violation

ROOT = Path(__file__).resolve().parents[1]
PLAN = Plan("harvest", 1, True, (Action("push", "secondary", 2, 0.08), Action("approach", "primary", 1)),
            ((1, "ripe"),), ((1, "occluded", 2),))
VALID = CheckResult(True, False, ())
BLOCKED = Violation("feasibility", "error", "collision_rigid", "blocked", (2,), "test", 1)


class Attempt:
    def to_json(self) -> dict[str, Any]:
        return {"attempt": 0}


def test_the_rule_planner_writes_planner_plan_verification_trace() -> None:
    facts = build_facts(load_scene(ROOT / "examples" / "fig4_leaf_occlusion.json"))
    result = RulePlanner().plan(facts)
    assert isinstance(result.plan, Plan) and isinstance(result.extras, RuleExtras)
    assert isinstance(result.extras.trace, BaselineTrace) and not result.hallucination
    assert list(result.to_json()) == ["planner", "plan", "verification", "trace"]
    assert result.to_json()["plan"] == result.plan.to_json() == result.plan_json


def test_the_solver_planner_writes_its_keys_in_order() -> None:
    facts = build_facts(load_scene(ROOT / "examples" / "harvest_rigid_stem.json"))
    result = AspPlanner(alternatives=1).plan(facts)
    assert list(result.to_json()) == ["planner", "plan", "verification", "cost", "preferences", "alternatives",
                                      "replans", "solve_s"]
    assert isinstance(result.extras, SolverExtras)
    assert all(isinstance(a, SolvedPlan) for a in result.extras.alternatives)
    failed = AspPlanner(RuleSet.load(consts=["max_actions=0"])).plan(facts)
    assert list(failed.to_json()) == ["planner", "plan", "verification", "cost", "preferences", "alternatives",
                                      "replans", "failure", "solve_s"]
    assert failed.to_json()["failure"] == {"reason": failed.failure} and failed.to_json()["cost"] is None


def test_a_fallback_comes_after_the_replans() -> None:
    result = PlannerResult("asp", PLAN, VALID, extras=SolverExtras({"60": "x", "50": "y"}, (0, 1),
                                                                   replans=(Replan(PLAN, (BLOCKED,)),),
                                                                   fallback="why", solve_s=0.5))
    out = result.to_json()
    assert list(out)[-3:] == ["replans", "fallback", "solve_s"]
    assert out["replans"] == [{"plan": PLAN.to_json(), "violations": [BLOCKED.to_json()]}]


def test_the_language_model_planner_keeps_the_plan_as_written() -> None:
    written = {"target_id": 1, "task": "harvest", "cooperation": True,
               "actions": [{"primitive": "push", "arm": "secondary", "object_id": 2, "displacement": 0.08},
                           {"primitive": "approach", "arm": "primary", "object_id": 1}]}
    result = PlannerResult("llm", PLAN, VALID, extras=LanguageModelExtras((Attempt(),), llm={"seed": 0}),
                           written=written)
    out = result.to_json()
    assert list(out) == ["planner", "plan", "verification", "hallucination", "failure", "repairs", "attempts", "llm"]
    assert out["plan"] is written and out["failure"] is None and out["attempts"] == [{"attempt": 0}]
    failed = replace(result, plan=None, written=None, failure="no valid plan after 4 attempt(s)")
    assert failed.to_json()["failure"] == {"reason": "no valid plan after 4 attempt(s)"}
    assert failed.to_json()["plan"] is None and not failed.accepted
    flagged = replace(result, extras=LanguageModelExtras((), hallucination=True))
    assert flagged.hallucination and flagged.to_json()["hallucination"] is True


def test_the_confidence_outcome_comes_last() -> None:
    rules = PlannerResult("rules", PLAN, VALID, extras=RuleExtras(BaselineTrace("harvest", (1,), (), (2,), True)))
    assert list(replace(rules, outcome=OUTCOME_PLAN).to_json())[-1] == "outcome"
    withheld = replace(rules, plan=None, verification=None, outcome=OUTCOME_REOBSERVE,
                       withheld=Withheld(("rel(1,occluded,2)",), PLAN))
    out = withheld.to_json()
    assert list(out) == ["planner", "plan", "verification", "trace", "outcome", "uncertain_facts",
                         "candidate_plan", "failure"]
    assert out["candidate_plan"] == PLAN.to_json() and out["failure"] is None
    llm = PlannerResult("llm", None, None, extras=LanguageModelExtras(()), outcome=OUTCOME_REOBSERVE,
                        withheld=Withheld((), PLAN, {"as": "written"}))
    assert list(llm.to_json()).index("failure") == 4, "the language model's failure key keeps its place"
    assert llm.to_json()["candidate_plan"] == {"as": "written"}
