"""Planners: the rule baseline (Algorithm 1), the solver planner, the language-model planner."""

from agrilogic.planners.base import BaselineTrace, FeasibilityCallback, Planner, PlannerResult
from agrilogic.planners.rules import RulePlanner

__all__ = ["BaselineTrace", "FeasibilityCallback", "Planner", "PlannerResult", "RulePlanner"]
