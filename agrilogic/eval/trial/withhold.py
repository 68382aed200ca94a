"""Confidence-aware FACTs in campaigns (``agrilogic campaign --confidence``; off by default).

The same rules as ``agrilogic plan --confidence`` (asp/confidence.lp through
:func:`agrilogic.confidence.uncertain_facts`): a plan that would be executed (accepted and
screened feasible) but whose decision rests on an uncertain critical FACT (an ``occluded``
relation of its target scored below ``confidence_band``) is withheld, and the trial's
outcome is ``re-observe``, counted apart from success, failure and aborts.

* ``reobserve``: every planner's accepted plan is checked.
* ``conservative``: the solver planner plans with confidence.lp's preference (it avoids such
  decisions when it can), then the check above runs; the language-model planner cannot plan
  conservatively and gets the check only (as with ``agrilogic plan``); the rule planner
  (Algorithm 1 is fixed) is refused, as ``agrilogic plan`` refuses it.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from agrilogic.confidence import MODES, ConfidenceConfig, uncertain_facts
from agrilogic.errors import InputError
from agrilogic.plan import Plan

#: The record's outcome when the plan was withheld.
REOBSERVE = "re-observe"


def check_modes(mode: str, planners: Iterable[str]) -> None:
    """Refuse an unknown mode, or ``conservative`` with the rule planner (one line).

    Raises:
        InputError: as ``agrilogic plan --confidence`` does.
    """
    ConfidenceConfig(mode)
    if mode == "conservative" and "rules" in planners:
        raise InputError("--confidence", "conservative planning needs --planner asp (Algorithm 1 is fixed); "
                         "use reobserve with the rule planner")


def planner_group(mode: str, planner: str) -> str:
    """The rule group the solver planner plans with (``planner_conservative`` adds confidence.lp)."""
    return "planner_conservative" if mode == "conservative" and planner == "asp" else "planner"


@dataclass(frozen=True)
class ConfidenceOutcome:
    """What the confidence check decided for one planner's trial.

    Attributes:
        mode: ``reobserve`` or ``conservative``.
        planning: ``conservative`` when the planner itself avoided uncertain decisions, else ``standard``.
        outcome: ``plan`` (checked: rests on no uncertain FACT), ``re-observe`` (withheld), or
            None (not checked: no plan would have been executed).
        uncertain_facts: the uncertain critical FACTs the decision rests on.
        candidate_plan: the withheld plan (re-observe only).
    """

    mode: str
    planning: str
    outcome: str | None
    uncertain_facts: tuple[str, ...] = ()
    candidate_plan: Mapping[str, Any] | None = None

    @property
    def withheld(self) -> bool:
        return self.outcome == REOBSERVE

    def to_json(self) -> dict[str, Any]:
        return {"mode": self.mode, "planning": self.planning, "outcome": self.outcome,
                "uncertain_facts": list(self.uncertain_facts),
                "candidate_plan": None if self.candidate_plan is None else dict(self.candidate_plan)}


def assess(mode: str, planner: str, rules: Any, facts: Any, plan: Mapping[str, Any] | None,
           feasible: bool) -> ConfidenceOutcome | None:
    """The confidence check of a planner's plan (None when the mode is ``off``).

    Only a plan that would be executed is checked (``plan`` given and ``feasible``), so an
    aborted trial stays an abort, like ``agrilogic plan`` which checks accepted plans only.
    """
    if mode == "off":
        return None
    planning = "conservative" if planner_group(mode, planner) == "planner_conservative" else "standard"
    if plan is None or not feasible:
        return ConfidenceOutcome(mode, planning, None)
    found = uncertain_facts(rules, facts, Plan.from_json(dict(plan)))
    if not found:
        return ConfidenceOutcome(mode, planning, "plan")
    return ConfidenceOutcome(mode, planning, REOBSERVE, found, dict(plan))


__all__ = ["MODES", "REOBSERVE", "ConfidenceOutcome", "assess", "check_modes", "planner_group"]
