"""'agrilogic why': why the planners do not choose a decision.

The answer comes from the programs themselves: the plan space with the errors
and planner exclusions made soft (relax.lp) says which rule or exclusion a
decision cannot escape; otherwise the solver planner's cost vectors, compared
level by level, say which preference (planner.lp) ranks it below the chosen plan.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

import clingo

from agrilogic.errors import InputError
from agrilogic.facts import FactSet
from agrilogic.ontology import Ontology
from agrilogic.plan import Plan
from agrilogic.planners.asp import PlanSpace, preferences
from agrilogic.planners.rules import RulePlanner
from agrilogic.planners.solved import plan_from_symbols
from agrilogic.ruleset import RuleSet
from agrilogic.scene import ID_MAX, ID_MIN
from agrilogic.verify import Verifier
from agrilogic.vocabulary import vocabulary_program


class Solvers(Protocol):
    """What the answer is computed with: the rules, the vocabulary and the verifier
    (a :class:`agrilogic.diagnose.Diagnoser` is one; ``Diagnoser.why`` calls :func:`why`)."""

    @property
    def rules(self) -> RuleSet: ...

    @property
    def onto(self) -> Ontology: ...

    @property
    def verifier(self) -> Verifier: ...


@dataclass(frozen=True)
class WhyAnswer:
    """Why the planners do (not) choose a decision."""

    decision: dict[str, Any]
    chosen: bool  # the solver planner's optimum makes this decision
    reasons: tuple[dict[str, Any], ...]  # each: kind, message, rule(s)
    best_plan: Plan | None  # the best plan that makes this decision, if any is valid
    planner_plan: Plan | None  # what the solver planner chooses
    baseline_decision: dict[str, Any]  # what Algorithm 1 chooses

    def to_json(self) -> dict[str, Any]:
        return {"decision": self.decision, "chosen_by_asp_planner": self.chosen, "reasons": list(self.reasons),
                "best_plan_with_decision": None if self.best_plan is None else self.best_plan.to_json(),
                "asp_planner_plan": None if self.planner_plan is None else self.planner_plan.to_json(),
                "baseline_decision": self.baseline_decision}

    def to_text(self) -> str:
        d = self.decision
        lines = [f"decision: task {d['task']}, target {d['target_id']}"]
        b = self.baseline_decision
        lines.append(f"rule baseline (Algorithm 1) chooses: task {b['task']}, target {b['target_id']}")
        if self.planner_plan is not None:
            p = self.planner_plan
            lines.append(f"asp planner chooses: task {p.task}, target {p.target_id}")
        if self.chosen:
            lines.append("the asp planner chooses this decision.")
        for r in self.reasons:
            lines.append(f"- [{r['kind']}] {r['message']}")
            for rule in r.get("rules", []):
                lines.append(f"    rule at {rule}")
        return "\n".join(lines) + "\n"


def why(self: Solvers, facts: FactSet, task: str, target: int | None) -> WhyAnswer:
    """Why the planners do (not) choose (task, target): the rule it breaks, the planner
    exclusion (excluded/1 of planner.lp), or the first preference that ranks it lower."""
    self.onto.require("task", task, "--task")
    if target is not None and not ID_MIN <= target <= ID_MAX:  # clingo integers are 32-bit
        raise InputError("--target", f"object ids are 32-bit integers in [{ID_MIN}, {ID_MAX}], got {target}")
    fn, num = clingo.Function, clingo.Number
    assume = [(fn("cand_task", [fn(task)]), True)]
    assume.append((fn("cand_no_target"), True) if target is None else (fn("cand_target", [num(target)]), True))
    text = f"claimed_obj({target}).\n" if target is not None else ""
    trace, base_plan = RulePlanner(self.rules, self.verifier).decide(facts)
    baseline = {"task": trace.task, "target_id": base_plan.target_id}
    space = PlanSpace(self.rules, facts, "planner", onto=self.onto)
    best, shown = space.best()
    prefs = preferences(shown)
    planner_plan = best.plan if best else None
    decision = {"task": task, "target_id": target}
    g = self.rules.control("why", facts.statements + vocabulary_program(self.onto), text)
    g.ground([("base", [])])
    g.ctl.assign_external(fn("relaxed"), True)
    models = g.models(assumptions=assume, optimal_only=True)
    reasons: list[dict[str, Any]] = []
    if not models:
        reasons.append({"kind": "impossible", "message": "no plan of the plan space makes this decision", "rules": []})
        return WhyAnswer(decision, False, tuple(reasons), None, planner_plan, baseline)
    forced_shown, _ = models[-1]
    forced = plan_from_symbols(forced_shown)
    errors = self.verifier.check_plan(facts, forced).errors
    for v in errors:
        reasons.append({"kind": f"rule:{v.category}", "message": v.message, "code": v.code, "rules": [v.rule]})
    for s in forced_shown:
        if s.name == "excluded":
            key = s.arguments[0].name
            locs = [loc for loc, _ in self.rules.locate("planner", "excluded", key)]
            reasons.append({"kind": "planner", "code": key, "rules": locs,
                            "message": f"excluded by the planner: {s.arguments[0]}"})
    valid_forced = not errors and not any(s.name == "excluded" for s in forced_shown)
    chosen = planner_plan is not None and (planner_plan.task, planner_plan.target_id) == (task, target)
    if valid_forced and best is not None and not chosen:
        levels = sorted(prefs, reverse=True)
        same = space.grounded.models(assumptions=assume, optimal_only=True)
        mine = list(same[-1][1]) if same else []
        for level, a, b in zip(levels, mine, best.cost, strict=False):
            if a != b:
                reasons.append({"kind": "preference", "priority": level, "rules": [
                    loc for loc, _ in self.rules.locate("planner", "preference", str(level))],
                    "message": f"preference {level} ({prefs[level]}): this decision costs {a}, the chosen plan {b}"})
                break
    return WhyAnswer(decision, chosen, tuple(reasons), forced if valid_forced else None, planner_plan, baseline)

