"""Planners: the rule baseline (Algorithm 1), the solver planner, the language-model planner."""

from agrilogic.planners.base import FeasibilityCallback, Planner, PlannerResult
from agrilogic.planners.rules import BaselineTrace, RulePlanner

__all__ = ["BaselineTrace", "FeasibilityCallback", "Planner", "PlannerResult", "RulePlanner"]
