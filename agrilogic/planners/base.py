"""What every planner returns, and the feasibility-callback type the planners accept.

Values flow typed between the stages: a planner gets a :class:`~agrilogic.facts.FactSet`
and returns a :class:`PlannerResult` holding a :class:`~agrilogic.plan.Plan`; the feasibility
gate gets that ``Plan`` and the admitted :class:`~agrilogic.scene.Scene`. JSON is written only
at the edges, by :meth:`PlannerResult.to_json` (the CLI's ``--json`` and the logs).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Protocol

from agrilogic.facts import FactSet
from agrilogic.plan import Plan
from agrilogic.scene import Scene
from agrilogic.verify import CheckResult
from agrilogic.violation import Violation

#: The planners by name, in the order every CLI lists them: the one list the CLI, `bag plan`, the
#: campaign and its resume check against.
PLANNER_NAMES = ("rules", "asp", "llm")

#: (plan, admitted scene) -> feasibility violations; empty when every primitive is feasible.
FeasibilityCallback = Callable[[Plan, Scene], tuple[Violation, ...]]

#: The decision outcome a confidence-aware run (``--confidence``) gives an accepted plan.
OUTCOME_PLAN, OUTCOME_REOBSERVE = "plan", "re-observe"


class Record(Protocol):
    """A value with a JSON form (e.g. one attempt of the language-model loop)."""

    def to_json(self) -> dict[str, Any]: ...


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


@dataclass(frozen=True)
class SolvedPlan:
    """One optimal answer of the plan space: the plan and its cost vector (highest priority first)."""

    plan: Plan
    cost: tuple[int, ...]

    def to_json(self) -> dict[str, Any]:
        return {"plan": self.plan.to_json(), "cost": list(self.cost)}


@dataclass(frozen=True)
class Replan:
    """A decision the feasibility gate rejected, and the gate's violations that made the planner re-plan."""

    plan: Plan
    violations: tuple[Violation, ...]

    def to_json(self) -> dict[str, Any]:
        return {"plan": self.plan.to_json(), "violations": [v.to_json() for v in self.violations]}


@dataclass(frozen=True)
class PlannerResult:
    """A planner's answer: the plan (or None on a planning failure) and the verifier's verdict.

    The optional fields are what a planner adds (None / empty when it adds nothing):

    Attributes:
        failure: why there is no plan (one line).
        trace: the rule planner's Algorithm 1 trace.
        cost, preferences: the solver planner's cost vector and its levels (priority -> what it
            prefers, highest first); ``preferences`` is set exactly for the solver planner.
        alternatives: the next-best valid decisions (``--alternatives``).
        replans: decisions the feasibility gate rejected, in order.
        fallback: why the plan is not the most preferred decision (after replans).
        solve_s: the solver planner's wall time [s].
        hallucination, repairs, attempts, llm: the language-model planner's trial-level flag,
            repair count, attempt records and configuration; ``attempts`` is set exactly for it.
        written: the accepted plan exactly as the language model wrote it (parsed JSON: key
            order, omitted defaults), so the logs keep the model's own answer.
        outcome, uncertain_facts, candidate_plan: the confidence-aware outcome (``plan`` or
            ``re-observe``), the uncertain FACTs the decision rests on and the withheld plan.
    """

    planner: str
    plan: Plan | None
    verification: CheckResult | None
    failure: str | None = None
    trace: BaselineTrace | None = None
    cost: tuple[int, ...] | None = None
    preferences: Mapping[str, str] | None = None
    alternatives: tuple[SolvedPlan, ...] = ()
    replans: tuple[Replan, ...] = ()
    fallback: str | None = None
    solve_s: float | None = None
    hallucination: bool = False
    repairs: int = 0
    attempts: tuple[Record, ...] | None = None
    llm: Mapping[str, Any] | None = None
    written: Any = None
    outcome: str | None = None
    uncertain_facts: tuple[str, ...] = ()
    candidate_plan: Plan | None = None
    candidate_written: Any = None

    @property
    def accepted(self) -> bool:
        return self.plan is not None and self.verification is not None and self.verification.valid

    @property
    def plan_json(self) -> Any:
        """The plan as JSON: as the model wrote it (language-model planner), else :meth:`Plan.to_json`."""
        if self.plan is None:
            return None
        return self.written if self.written is not None else self.plan.to_json()

    def to_json(self) -> dict[str, Any]:
        """The result as one JSON object; the key order is the one logs and golden files pin."""
        out: dict[str, Any] = {
            "planner": self.planner,
            "plan": self.plan_json,
            "verification": self.verification.to_json() if self.verification else None,
        }
        failure = None if self.failure is None else {"reason": self.failure}
        if self.trace is not None:
            out["trace"] = self.trace.to_json()
        if self.preferences is not None:
            out["cost"] = None if self.cost is None else list(self.cost)
            out["preferences"] = dict(self.preferences)
            out["alternatives"] = [a.to_json() for a in self.alternatives]
            out["replans"] = [r.to_json() for r in self.replans]
            if self.fallback:
                out["fallback"] = self.fallback
            if failure is not None:
                out["failure"] = failure
            out["solve_s"] = self.solve_s
        if self.attempts is not None:
            out["hallucination"] = self.hallucination
            out["failure"] = failure
            out["repairs"] = self.repairs
            out["attempts"] = [a.to_json() for a in self.attempts]
            out["llm"] = dict(self.llm or {})
        if self.outcome is not None:
            out["outcome"] = self.outcome
        if self.outcome == OUTCOME_REOBSERVE:
            out["uncertain_facts"] = list(self.uncertain_facts)
            out["candidate_plan"] = self.candidate_written if self.candidate_written is not None else (
                None if self.candidate_plan is None else self.candidate_plan.to_json())
            out["failure"] = None
        return out


class Planner(Protocol):
    """Anything that maps a FACT set to a :class:`PlannerResult`."""

    name: str

    def plan(self, facts: FactSet) -> PlannerResult: ...
