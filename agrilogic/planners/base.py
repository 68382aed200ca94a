"""What every planner returns, and the feasibility-callback type the planners accept."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol

from agrilogic.facts import FactSet
from agrilogic.verify import CheckResult
from agrilogic.violation import Violation

#: (plan JSON, raw scene JSON) -> feasibility violations; empty when every primitive is feasible.
FeasibilityCallback = Callable[[dict[str, Any], Mapping[str, Any]], tuple[Violation, ...]]


@dataclass(frozen=True)
class PlannerResult:
    """A planner's answer: the plan (or None on a planning failure) and the verifier's verdict.

    ``extra`` holds planner-specific keys (``trace``, ``attempts``, ``cost`` ...) that
    :meth:`to_json` merges in at the top level.
    """

    planner: str
    plan: dict[str, Any] | None
    verification: CheckResult | None
    extra: Mapping[str, Any] = field(default_factory=dict)

    @property
    def accepted(self) -> bool:
        return self.plan is not None and self.verification is not None and self.verification.valid

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "planner": self.planner,
            "plan": self.plan,
            "verification": self.verification.to_json() if self.verification else None,
        }
        out.update(self.extra)
        return out


class Planner(Protocol):
    """Anything that maps a FACT set to a :class:`PlannerResult`."""

    name: str

    def plan(self, facts: FactSet) -> PlannerResult: ...
