"""What every planner returns, and the feasibility-callback type the planners accept.

Values flow typed between the stages: a planner gets a :class:`~agrilogic.facts.FactSet`
and returns a :class:`PlannerResult` holding a :class:`~agrilogic.plan.Plan`; the feasibility
gate gets that ``Plan`` and the admitted :class:`~agrilogic.scene.Scene`. JSON is written only
at the edges, by :meth:`PlannerResult.to_json` (the CLI's ``--json`` and the logs).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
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


class Extras(Protocol):
    """What one planner adds to its result (:class:`RuleExtras`, :class:`SolverExtras`,
    :class:`LanguageModelExtras`): its own JSON fields, written after ``verification``."""

    @property
    def hallucination(self) -> bool: ...

    def json_fields(self, failure: str | None) -> dict[str, Any]: ...


@dataclass(frozen=True)
class RuleExtras:
    """The rule planner's addition: its Algorithm 1 trace."""

    trace: BaselineTrace

    @property
    def hallucination(self) -> bool:
        return False

    def json_fields(self, failure: str | None) -> dict[str, Any]:
        return {"trace": self.trace.to_json()}


@dataclass(frozen=True)
class SolverExtras:
    """The solver planner's addition.

    Attributes:
        preferences: its cost levels (priority -> what it prefers, highest first).
        cost: the plan's cost vector (None without a plan).
        alternatives: the next-best valid decisions (``--alternatives``).
        replans: decisions the feasibility gate rejected, in order.
        fallback: why the plan is not the most preferred decision (after replans).
        solve_s: its wall time [s].
    """

    preferences: Mapping[str, str]
    cost: tuple[int, ...] | None = None
    alternatives: tuple[SolvedPlan, ...] = ()
    replans: tuple[Replan, ...] = ()
    fallback: str | None = None
    solve_s: float | None = None

    @property
    def hallucination(self) -> bool:
        return False

    def json_fields(self, failure: str | None) -> dict[str, Any]:
        out: dict[str, Any] = {"cost": None if self.cost is None else list(self.cost),
                               "preferences": dict(self.preferences),
                               "alternatives": [a.to_json() for a in self.alternatives],
                               "replans": [r.to_json() for r in self.replans]}
        if self.fallback:
            out["fallback"] = self.fallback
        if failure is not None:
            out["failure"] = {"reason": failure}
        out["solve_s"] = self.solve_s
        return out


@dataclass(frozen=True)
class LanguageModelExtras:
    """The language-model planner's addition.

    Attributes:
        attempts: its attempt records (:class:`agrilogic.planners.llm.loop.Attempt`), in order.
        hallucination: the trial-level flag (any attempt cited a non-FACT).
        repairs: how many repairs it made.
        llm: its configuration, as recorded.
    """

    attempts: tuple[Record, ...]
    hallucination: bool = False
    repairs: int = 0
    llm: Mapping[str, Any] = field(default_factory=dict)

    def json_fields(self, failure: str | None) -> dict[str, Any]:
        return {"hallucination": self.hallucination, "failure": None if failure is None else {"reason": failure},
                "repairs": self.repairs, "attempts": [a.to_json() for a in self.attempts], "llm": dict(self.llm)}


@dataclass(frozen=True)
class Withheld:
    """A confidence-aware run's withheld decision (outcome ``re-observe``): the uncertain FACTs it
    rests on and the plan (``written``: as the language model wrote it, when it did)."""

    uncertain_facts: tuple[str, ...]
    plan: Plan | None
    written: Any = None

    def plan_json(self) -> Any:
        return self.written if self.written is not None else (None if self.plan is None else self.plan.to_json())


@dataclass(frozen=True)
class PlannerResult:
    """A planner's answer: the plan (or None on a planning failure) and the verifier's verdict.

    Attributes:
        failure: why there is no plan (one line).
        extras: what the planner adds (:class:`RuleExtras`, :class:`SolverExtras`,
            :class:`LanguageModelExtras`).
        written: the accepted plan exactly as the language model wrote it (parsed JSON: key
            order, omitted defaults), so the logs keep the model's own answer.
        outcome: the confidence-aware outcome (``plan`` or ``re-observe``); None when not checked.
        withheld: the decision withheld by the confidence check (outcome ``re-observe``).
    """

    planner: str
    plan: Plan | None
    verification: CheckResult | None
    failure: str | None = None
    extras: Extras | None = None
    written: Any = None
    outcome: str | None = None
    withheld: Withheld | None = None

    @property
    def accepted(self) -> bool:
        return self.plan is not None and self.verification is not None and self.verification.valid

    @property
    def hallucination(self) -> bool:
        """The trial-level hallucination flag (the language-model planner's; False for the others)."""
        return self.extras is not None and self.extras.hallucination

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
        if self.extras is not None:
            out.update(self.extras.json_fields(self.failure))
        if self.outcome is not None:
            out["outcome"] = self.outcome
        if self.outcome == OUTCOME_REOBSERVE:
            out["uncertain_facts"] = list(self.withheld.uncertain_facts) if self.withheld else []
            out["candidate_plan"] = self.withheld.plan_json() if self.withheld else None
            out["failure"] = None
        return out


class Planner(Protocol):
    """Anything that maps a FACT set to a :class:`PlannerResult`."""

    name: str

    def plan(self, facts: FactSet) -> PlannerResult: ...
