"""The one planner dispatch: a typed :class:`PlannerConfig` -> the planner it names.

``agrilogic plan`` / ``bag plan`` (:func:`agrilogic.cli.plan_commands.planner_of`), a campaign
trial (:mod:`agrilogic.eval.trial.planning`) and the replays (:mod:`agrilogic.eval.replay.replanner`)
all build their planner here, so a planner name, its options and the confidence mode's effect on
it (:func:`agrilogic.confidence.planner_group`) are read in one place.
"""

from __future__ import annotations

from dataclasses import dataclass

from agrilogic.confidence import planner_group, refuse_conservative
from agrilogic.errors import InputError
from agrilogic.planners.asp import AspPlanner
from agrilogic.planners.base import FeasibilityCallback, Planner
from agrilogic.planners.llm import LLMOptions, LLMPlanner
from agrilogic.planners.llm.backend import Backend
from agrilogic.planners.rules import RulePlanner
from agrilogic.solver.ruleset import RuleSet
from agrilogic.verify import Verifier


@dataclass(frozen=True)
class PlannerConfig:
    """Which planner, and its options.

    Attributes:
        name: one of :data:`~agrilogic.planners.base.PLANNER_NAMES` (the parsers offer no other).
        confidence: the ``--confidence`` mode (``conservative``: the solver planner plans with
            confidence.lp's preference; the rule planner refuses it).
        alternatives: how many next-best decisions the solver planner reports.
        llm: the language-model planner's options (None: the defaults).
        backend: a ready language-model backend (None: built from ``llm`` on first use).
    """

    name: str
    confidence: str = "off"
    alternatives: int = 0
    llm: LLMOptions | None = None
    backend: Backend | None = None


def make_planner(config: PlannerConfig, rules: RuleSet, verifier: Verifier,
                 feasibility: FeasibilityCallback | None = None) -> Planner:
    """The planner ``config`` names, screening with ``feasibility`` when given (the rule planner
    on its one plan, the others inside their re-plan / repair loops).

    Raises:
        InputError: an unknown planner name, or ``conservative`` with the rule planner.
    """
    if config.name == "rules":
        refuse_conservative(config.confidence, ("rules",))
        return RulePlanner(rules, verifier, feasibility=feasibility)
    if config.name == "asp":
        return AspPlanner(rules, verifier, alternatives=config.alternatives,
                          group=planner_group(config.confidence, "asp"), feasibility=feasibility)
    if config.name == "llm":
        return LLMPlanner(config.llm or LLMOptions(), backend=config.backend, verifier=verifier,
                          feasibility=feasibility)
    raise InputError("--planner", f"unknown planner {config.name!r}")  # the parsers offer PLANNER_NAMES only
