"""Confidence-aware FACTs (off by default): re-observe or plan conservatively -- the one policy
``agrilogic plan --confidence`` (:func:`apply`), ``bag plan`` and a campaign trial
(:func:`assess`, ``agrilogic campaign --confidence``) use.

What counts as uncertain, and which FACTs a decision rests on, is asp/confidence.lp
(:func:`uncertain_facts`); this module turns the answer into the ``re-observe`` decision outcome
(counted apart from success and failure):

* ``reobserve``: every planner's accepted plan is checked; one resting on an uncertain critical
  FACT (an ``occluded`` relation of its target scored below ``confidence_band``) is withheld.
* ``conservative``: the solver planner plans with confidence.lp's preference (it avoids such
  decisions when it can, :func:`planner_group`), then the check above runs; the language-model
  planner cannot plan conservatively and gets the check only; the rule planner (Algorithm 1 is
  fixed) is refused (:func:`refuse_conservative`).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, replace
from typing import NotRequired, TypedDict

from agrilogic.errors import InputError
from agrilogic.facts import FactSet
from agrilogic.plan import Plan, PlanJson
from agrilogic.planners.base import OUTCOME_PLAN, OUTCOME_REOBSERVE, PlannerResult, Withheld
from agrilogic.solver.ruleset import RuleSet

MODES = ("off", "conservative", "reobserve")
#: The outcome of a withheld decision (a trial record's ``confidence.outcome``, ``plan``'s ``outcome``).
REOBSERVE = OUTCOME_REOBSERVE


@dataclass(frozen=True)
class ConfidenceConfig:
    """``mode``: off | conservative (the asp planner avoids uncertain decisions, then re-observes
    if it cannot) | reobserve (any planner: a decision resting on an uncertain FACT is not executed)."""

    mode: str = "off"

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise InputError("--confidence", f"unknown mode {self.mode!r} (expected one of: {', '.join(MODES)})")


def refuse_conservative(mode: str, planners: Iterable[str]) -> None:
    """Refuse ``conservative`` with the rule planner (Algorithm 1 is fixed).

    Raises:
        InputError: one line, the same for ``plan``, ``bag plan`` and a campaign.
    """
    if mode == "conservative" and "rules" in planners:
        raise InputError("--confidence", "conservative planning needs --planner asp (Algorithm 1 is fixed); "
                         "use reobserve with the rule planner")


def check_modes(mode: str, planners: Iterable[str]) -> None:
    """Refuse an unknown mode, or ``conservative`` with the rule planner (one line).

    Raises:
        InputError: as ``agrilogic plan --confidence`` does.
    """
    ConfidenceConfig(mode)
    refuse_conservative(mode, planners)


def planner_group(mode: str, planner: str) -> str:
    """The rule group the solver planner plans with (``planner_conservative`` adds confidence.lp)."""
    return "planner_conservative" if mode == "conservative" and planner == "asp" else "planner"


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
    return replace(result, plan=None, verification=None, outcome=OUTCOME_REOBSERVE,
                   withheld=Withheld(found, result.plan, result.written), written=None, failure=None)


class ConfidenceJson(TypedDict):
    """A trial record's ``confidence`` block (:meth:`ConfidenceOutcome.to_json`)."""

    mode: str
    outcome: str | None
    planning: NotRequired[str]
    uncertain_facts: NotRequired[list[str]]
    candidate_plan: NotRequired[PlanJson | None]


@dataclass(frozen=True)
class ConfidenceOutcome:
    """What the confidence check decided for one planner's trial.

    Attributes:
        mode: ``reobserve`` or ``conservative``.
        planning: ``conservative`` when the planner itself avoided uncertain decisions, else ``standard``.
        outcome: ``plan`` (checked: rests on no uncertain FACT), ``re-observe`` (withheld), or
            None (not checked: no plan would have been executed).
        uncertain_facts: the uncertain critical FACTs the decision rests on.
        candidate_plan: the withheld plan as the trial record keeps it (re-observe only).
    """

    mode: str
    planning: str
    outcome: str | None
    uncertain_facts: tuple[str, ...] = ()
    candidate_plan: PlanJson | None = None

    @property
    def withheld(self) -> bool:
        return self.outcome == REOBSERVE

    def to_json(self) -> ConfidenceJson:
        return {"mode": self.mode, "planning": self.planning, "outcome": self.outcome,
                "uncertain_facts": list(self.uncertain_facts),
                "candidate_plan": None if self.candidate_plan is None else PlanJson(**self.candidate_plan)}


def assess(mode: str, planner: str, rules: RuleSet, facts: FactSet, plan: Plan | None, feasible: bool,
           written: PlanJson | None = None) -> ConfidenceOutcome | None:
    """The confidence check of a trial's plan (None when the mode is ``off``).

    Only a plan that would be executed is checked (``plan`` given and ``feasible``), so an
    aborted trial stays an abort, like ``agrilogic plan`` which checks accepted plans only.
    ``written``: the plan as the record keeps it (the language model's own JSON); default
    :meth:`Plan.to_json`.
    """
    if mode == "off":
        return None
    planning = "conservative" if planner_group(mode, planner) == "planner_conservative" else "standard"
    if plan is None or not feasible:
        return ConfidenceOutcome(mode, planning, None)
    found = uncertain_facts(rules, facts, plan)
    if not found:
        return ConfidenceOutcome(mode, planning, OUTCOME_PLAN)
    candidate = PlanJson(**written) if written is not None else plan.to_json()
    return ConfidenceOutcome(mode, planning, REOBSERVE, found, candidate)
