"""'agrilogic why': why the planners do not choose a decision.

The answer comes from the programs themselves: the plan space with the errors
and planner exclusions made soft (relax.lp) says which rule or exclusion a
decision cannot escape; otherwise the solver planner's cost vectors, compared
level by level, say which preference (planner.lp) ranks it below the chosen plan.
The warrant conditions the answer checked come with this scene's counts, as
agronomy.lp's ``warrant/5`` states them (the #const values as the rules hold them,
``-c`` included). With a feasibility callback (``why --feasibility``) the solver
planner re-plans around infeasible primitives, as ``plan --feasibility`` does, and
the best plan of the decision is screened by the motion gate.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NotRequired, Protocol, TypedDict

import clingo

from agrilogic.errors import InputError
from agrilogic.facts import FactSet
from agrilogic.jsonio import JsonObject
from agrilogic.ontology import Ontology
from agrilogic.plan import Plan
from agrilogic.planners.asp import AspPlanner, PlanSpace, preferences
from agrilogic.planners.base import FeasibilityCallback, SolverExtras
from agrilogic.planners.rules import RulePlanner
from agrilogic.planners.solved import plan_from_symbols
from agrilogic.scene import ID_MAX, ID_MIN
from agrilogic.solver.ruleset import RuleSet
from agrilogic.solver.vocabulary import vocabulary_program
from agrilogic.verify import Verifier


class Solvers(Protocol):
    """What the answer is computed with: the rules, the vocabulary and the verifier
    (a :class:`agrilogic.diagnose.Diagnoser` is one; ``Diagnoser.why`` calls :func:`why`)."""

    @property
    def rules(self) -> RuleSet: ...

    @property
    def onto(self) -> Ontology: ...

    @property
    def verifier(self) -> Verifier: ...


def _target(target_id: int | None) -> str:
    return "none" if target_id is None else str(target_id)


@dataclass(frozen=True)
class Warrant:
    """One warrant condition of agronomy.lp: ``task`` needs ``need`` of ``counted``; the scene has ``have``."""

    task: str
    counted: str
    constant: str  # the #const that sets ``need``, "" when none does
    need: int
    have: int
    rule: str  # file:line of the warrant/5 rule

    @property
    def met(self) -> bool:
        return self.have >= self.need

    def to_json(self) -> JsonObject:
        return {"task": self.task, "counted": self.counted, "constant": self.constant or None,
                "need": self.need, "have": self.have, "met": self.met, "rule": self.rule}

    def to_text(self) -> str:
        const = f" ({self.constant})" if self.constant else ""
        return (f"{self.task} needs >= {self.need} {self.counted}{const}; this scene has {self.have}: "
                f"{'warranted' if self.met else 'not warranted'}")


class Decision(TypedDict):
    """A decision (task, target) as JSON."""

    task: str
    target_id: int | None


class Reason(TypedDict):
    """One reason a decision is (not) chosen, as JSON: its kind, message and rule locations."""

    kind: str
    message: str
    code: NotRequired[str]
    priority: NotRequired[int]
    rules: list[str]


@dataclass(frozen=True)
class WhyAnswer:
    """Why the planners do (not) choose a decision."""

    decision: Decision
    chosen: bool  # the solver planner's optimum makes this decision
    reasons: tuple[Reason, ...]  # each: kind, message, rule(s)
    best_plan: Plan | None  # the best plan that makes this decision, if any is valid
    planner_plan: Plan | None  # what the solver planner chooses
    baseline_decision: Decision  # what Algorithm 1 chooses
    warrants: tuple[Warrant, ...] = ()  # the warrant conditions checked for this decision
    feasibility: bool = False  # the planner re-planned around the motion gate
    planner_failure: str | None = None  # why the solver planner has no plan, when it has none

    def to_json(self) -> dict[str, object]:
        return {"decision": self.decision, "chosen_by_asp_planner": self.chosen, "reasons": list(self.reasons),
                "warrants": [w.to_json() for w in self.warrants], "feasibility": self.feasibility,
                "best_plan_with_decision": None if self.best_plan is None else self.best_plan.to_json(),
                "asp_planner_plan": None if self.planner_plan is None else self.planner_plan.to_json(),
                "asp_planner_failure": self.planner_failure,
                "baseline_decision": self.baseline_decision}

    def to_text(self) -> str:
        d = self.decision
        lines = [f"decision: task {d['task']}, target {_target(d['target_id'])}"]
        b = self.baseline_decision
        lines.append(f"rule baseline (Algorithm 1) chooses: task {b['task']}, target {_target(b['target_id'])}")
        gate = " with the motion gate (--feasibility)" if self.feasibility else ""
        if self.planner_plan is not None:
            p = self.planner_plan
            lines.append(f"asp planner chooses{gate}: task {p.task}, target {_target(p.target_id)}")
        else:
            lines.append(f"asp planner{gate} has no plan: {self.planner_failure or 'no valid plan'}")
        for w in self.warrants:
            lines.append(f"- [warrant] {w.to_text()}")
            lines.append(f"    rule at {w.rule}")
        if self.chosen:
            lines.append("the asp planner chooses this decision.")
        for r in self.reasons:
            lines.append(f"- [{r['kind']}] {r['message']}")
            for rule in r.get("rules", []):
                lines.append(f"    rule at {rule}")
        return "\n".join(lines) + "\n"


def warrants(rules: RuleSet, facts: FactSet, tasks: tuple[str, ...] = ()) -> tuple[Warrant, ...]:
    """The warrant conditions (agronomy.lp's ``warrant/5``) of ``tasks`` (all when empty) with this
    scene's counts, solved with the rules in force; none when the rules state no warrant/5."""
    shown = rules.solve("baseline", facts.statements, "#show warrant/5.")
    out = []
    for s in shown:
        if s.name != "warrant" or len(s.arguments) != 5:
            continue
        task, counted, const, need, have = s.arguments
        if tasks and task.name not in tasks:
            continue
        locs = rules.locate("baseline", "warrant", task.name)
        out.append(Warrant(task.name, counted.string, const.string, need.number, have.number,
                           locs[0][0] if locs else ""))
    return tuple(sorted(out, key=lambda w: w.task))


def why(self: Solvers, facts: FactSet, task: str, target: int | None,
        feasibility: FeasibilityCallback | None = None) -> WhyAnswer:
    """Why the planners do (not) choose (task, target): the rule it breaks, the planner
    exclusion (excluded/1 of planner.lp), the motion gate's verdict (with ``feasibility``), or
    the first preference that ranks it lower; with the warrant conditions the decision rests on."""
    self.onto.require("task", task, "--task")
    if target is not None and not ID_MIN <= target <= ID_MAX:  # clingo integers are 32-bit
        raise InputError("--target", f"object ids are 32-bit integers in [{ID_MIN}, {ID_MAX}], got {target}")
    fn, num = clingo.Function, clingo.Number
    assume = [(fn("cand_task", [fn(task)]), True)]
    assume.append((fn("cand_no_target"), True) if target is None else (fn("cand_target", [num(target)]), True))
    text = f"claimed_obj({target}).\n" if target is not None else ""
    trace, base_plan = RulePlanner(self.rules, self.verifier).decide(facts)
    baseline: Decision = {"task": trace.task, "target_id": base_plan.target_id}
    space = PlanSpace(self.rules, facts, "planner", onto=self.onto)
    best, shown = space.best()
    prefs = preferences(shown)
    planner_plan = best.plan if best else None
    best_cost = best.cost if best else ()
    failure = None if best else "no valid plan exists for these FACTs and rules"
    if feasibility is not None:  # the planner's choice as plan --feasibility makes it
        gated = AspPlanner(self.rules, self.verifier, feasibility=feasibility).plan(facts)
        solver = gated.extras if isinstance(gated.extras, SolverExtras) else None
        planner_plan, best_cost, failure = gated.plan, (solver.cost if solver else None) or (), gated.failure
    acting = tuple(t for t in self.onto.tasks if t != "idle")
    checked = warrants(self.rules, facts, (task,) if task in acting else acting)
    decision: Decision = {"task": task, "target_id": target}
    g = self.rules.control("why", facts.statements + vocabulary_program(self.onto), text)
    g.ground([("base", [])])
    g.ctl.assign_external(fn("relaxed"), True)
    models = g.models(assumptions=assume, optimal_only=True)
    reasons: list[Reason] = []

    def answer(chosen: bool, plan: Plan | None) -> WhyAnswer:
        return WhyAnswer(decision, chosen, tuple(reasons), plan, planner_plan, baseline, checked,
                         feasibility is not None, failure)

    if not models:
        reasons.append({"kind": "impossible", "message": "no plan of the plan space makes this decision", "rules": []})
        return answer(False, None)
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
    if valid_forced and feasibility is not None:
        for v in (v for v in feasibility(forced, facts.scene) if v.is_error):
            valid_forced = False
            reasons.append({"kind": "feasibility", "code": v.code, "rules": [v.rule],
                            "message": f"the best plan with this decision is infeasible: {v.message}"})
    chosen = planner_plan is not None and (planner_plan.task, planner_plan.target_id) == (task, target)
    if valid_forced and planner_plan is not None and not chosen:
        levels = sorted(prefs, reverse=True)
        same = space.grounded.models(assumptions=assume, optimal_only=True)
        mine = list(same[-1][1]) if same else []
        for level, a, b in zip(levels, mine, best_cost, strict=False):
            if a != b:
                reasons.append({"kind": "preference", "priority": level, "rules": [
                    loc for loc, _ in self.rules.locate("planner", "preference", str(level))],
                    "message": f"preference {level} ({prefs[level]}): this decision costs {a}, the chosen plan {b}"})
                break
    return answer(chosen, forced if valid_forced else None)
