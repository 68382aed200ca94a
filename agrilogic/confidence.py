"""Confidence-aware FACTs (off by default): re-observe or plan conservatively.

What counts as uncertain, and which FACTs a decision rests on, is asp/confidence.lp;
this module runs it on a planner's result and turns the answer into the
``re-observe`` decision outcome (counted apart from success and failure).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from agrilogic.errors import InputError
from agrilogic.facts import FactSet
from agrilogic.plan import Plan
from agrilogic.planners.base import OUTCOME_PLAN, OUTCOME_REOBSERVE, PlannerResult
from agrilogic.solver.ruleset import RuleSet

MODES = ("off", "conservative", "reobserve")


@dataclass(frozen=True)
class ConfidenceConfig:
    """``mode``: off | conservative (the asp planner avoids uncertain decisions, then re-observes
    if it cannot) | reobserve (any planner: a decision resting on an uncertain FACT is not executed)."""

    mode: str = "off"

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise InputError("--confidence", f"unknown mode {self.mode!r} (expected one of: {', '.join(MODES)})")


def uncertain_facts(rules: RuleSet, facts: FactSet, plan: Plan) -> tuple[str, ...]:
    """The uncertain critical FACTs the plan's decision rests on (reobserve/1 of confidence.lp)."""
    text = "".join(f"{a}.\n" for a in plan.candidate_atoms())
    shown = rules.solve("confidence", facts.statements, text)
    return tuple(sorted(str(s.arguments[0]) for s in shown if s.name == "reobserve"))


def apply(config: ConfidenceConfig, rules: RuleSet, facts: FactSet, result: PlannerResult) -> PlannerResult:
    """Turn an accepted plan that rests on uncertain FACTs into the re-observe outcome."""
    if config.mode == "off" or not result.accepted or result.plan is None:
        return result
    found = uncertain_facts(rules, facts, result.plan)
    if not found:
        return replace(result, outcome=OUTCOME_PLAN)
    return replace(result, plan=None, verification=None, outcome=OUTCOME_REOBSERVE, uncertain_facts=found,
                   candidate_plan=result.plan, candidate_written=result.written, written=None, failure=None)
