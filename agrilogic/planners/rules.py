"""The rule-based baseline planner: Algorithm 1 of the paper, run as asp/baseline.lp.

All decisions (task, target set, occluder sets, cooperation, the one chosen
target, its pushes and evidence) are made by the clingo program; this module
only reads the answer back and lays it out in the decision schema, then has
the verifier check it like any other plan.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import clingo

from agrilogic.errors import RulesError
from agrilogic.facts import FactSet
from agrilogic.planners.base import PlannerResult
from agrilogic.ruleset import RuleSet
from agrilogic.verify import Verifier


@dataclass(frozen=True)
class BaselineTrace:
    """Algorithm 1 over the whole target set V*, exactly as the paper writes it (Eqs. 30-31)."""

    task: str
    targets: tuple[int, ...]
    rigid_occluders: tuple[int, ...]
    flexible_occluders: tuple[int, ...]
    cooperation: bool

    def to_json(self) -> dict[str, Any]:
        return {
            "task": self.task,
            "targets": list(self.targets),
            "rigid_occluders": list(self.rigid_occluders),
            "flexible_occluders": list(self.flexible_occluders),
            "cooperation": self.cooperation,
        }


def _ints(shown: list[clingo.Symbol], name: str) -> tuple[int, ...]:
    return tuple(sorted(s.arguments[0].number for s in shown if s.name == name and len(s.arguments) == 1))


class RulePlanner:
    """``--planner rules``: Algorithm 1 as a clingo program, then verified."""

    name = "rules"

    def __init__(self, rules: RuleSet | None = None, verifier: Verifier | None = None) -> None:
        self.rules = rules or RuleSet.load()
        self.verifier = verifier or Verifier(self.rules)

    def decide(self, facts: FactSet) -> tuple[BaselineTrace, dict[str, Any]]:
        """Run asp/baseline.lp; return the trace and the plan JSON."""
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
        actions: list[dict[str, Any]] = [
            {"primitive": "push", "arm": "secondary", "object_id": j, "displacement": displacement_m}
            for j in pushes
        ]
        if task != "idle":
            actions.append({"primitive": "approach", "arm": "primary", "object_id": chosen[0]})
        attrs = sorted(
            (s.arguments[0].number, str(s.arguments[1])) for s in shown if s.name == "plan_evidence_attr"
        )
        rels = sorted(
            (s.arguments[0].number, str(s.arguments[1]), s.arguments[2].number)
            for s in shown if s.name == "plan_evidence_rel"
        )
        plan = {
            "task": task,
            "target_id": chosen[0] if task != "idle" else None,
            "cooperation": bool(pushes),
            "actions": actions,
            "evidence": {"attributes": [list(a) for a in attrs], "relations": [list(r) for r in rels]},
        }
        return trace, plan

    def plan(self, facts: FactSet) -> PlannerResult:
        trace, plan = self.decide(facts)
        check = self.verifier.check(facts, plan)
        return PlannerResult("rules", plan, check, {"trace": trace.to_json()})


def _push_displacement_m(shown: list[clingo.Symbol], rules: RuleSet) -> float:
    for s in shown:
        if s.name == "default_push_mm" and len(s.arguments) == 1:
            return s.arguments[0].number / 1000.0
    raise RulesError("baseline.lp must show default_push_mm/1 (millimetres, from domain.lp)")
