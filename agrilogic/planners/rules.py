"""The rule-based baseline planner: Algorithm 1 of the paper, run as asp/baseline.lp.

All decisions (task, target set, occluder sets, cooperation, the one chosen
target, its pushes and evidence) are made by the clingo program; this module
only reads the answer back and lays it out in the decision schema, then has
the verifier check it like any other plan.
"""

from __future__ import annotations

import clingo

from agrilogic.errors import RulesError
from agrilogic.facts import FactSet
from agrilogic.plan import Action, Plan
from agrilogic.planners.base import BaselineTrace, FeasibilityCallback, PlannerResult, RuleExtras
from agrilogic.solver.ruleset import RuleSet
from agrilogic.verify import Verifier


def _ints(shown: list[clingo.Symbol], name: str) -> tuple[int, ...]:
    return tuple(sorted(s.arguments[0].number for s in shown if s.name == name and len(s.arguments) == 1))


class RulePlanner:
    """``--planner rules``: Algorithm 1 as a clingo program, then verified."""

    name = "rules"

    def __init__(self, rules: RuleSet | None = None, verifier: Verifier | None = None,
                 feasibility: FeasibilityCallback | None = None) -> None:
        self.rules = rules or RuleSet.load()
        self.verifier = verifier or Verifier(self.rules)
        self.feasibility = feasibility

    def decide(self, facts: FactSet) -> tuple[BaselineTrace, Plan]:
        """Run asp/baseline.lp; return the trace and the plan."""
        shown = self.rules.solve("baseline", facts.statements)
        tasks = [str(s.arguments[0]) for s in shown if s.name == "alg_task"]
        if len(tasks) != 1:
            raise RulesError(f"baseline.lp must derive exactly one alg_task/1, derived {sorted(tasks)}")
        task = tasks[0]
        trace = BaselineTrace(
            task=task,
            targets=_ints(shown, "vstar"),
            rigid_occluders=_ints(shown, "v_rig"),
            flexible_occluders=_ints(shown, "v_flex"),
            cooperation=any(s.name == "alg_coop" for s in shown),
        )
        chosen = _ints(shown, "chosen")
        if task != "idle" and len(chosen) != 1:
            raise RulesError(f"baseline.lp must choose one target for {task}, chose {list(chosen)}")
        pushes = _ints(shown, "plan_push")
        displacement_m = _push_displacement_m(shown, self.rules)
        actions = [Action("push", "secondary", j, displacement_m) for j in pushes]
        if task != "idle":
            actions.append(Action("approach", "primary", chosen[0]))
        attrs = sorted(
            (s.arguments[0].number, str(s.arguments[1])) for s in shown if s.name == "plan_evidence_attr"
        )
        rels = sorted(
            (s.arguments[0].number, str(s.arguments[1]), s.arguments[2].number)
            for s in shown if s.name == "plan_evidence_rel"
        )
        plan = Plan(task, chosen[0] if task != "idle" else None, bool(pushes), tuple(actions),
                    tuple(attrs), tuple(rels))
        return trace, plan

    def plan(self, facts: FactSet) -> PlannerResult:
        """Decide, verify once; with a feasibility callback, a valid plan is also screened and the
        gate's violations join the same verdict (Algorithm 1 is fixed: it cannot re-plan)."""
        return self.verified(facts, *self.decide(facts))

    def verified(self, facts: FactSet, trace: BaselineTrace, plan: Plan) -> PlannerResult:
        """:meth:`plan` for a decision :meth:`decide` already made on ``facts`` (a campaign trial
        solves Algorithm 1 once, for its baseline, and reuses it)."""
        check = self.verifier.check_plan(facts, plan)
        if self.feasibility is not None and check.valid:
            check = self.verifier.merged(check, self.feasibility(plan, facts.scene))
        return PlannerResult("rules", plan, check, extras=RuleExtras(trace))


def _push_displacement_m(shown: list[clingo.Symbol], rules: RuleSet) -> float:
    for s in shown:
        if s.name == "default_push_mm" and len(s.arguments) == 1:
            return s.arguments[0].number / 1000.0
    raise RulesError("baseline.lp must show default_push_mm/1 (millimetres, from domain.lp)")
