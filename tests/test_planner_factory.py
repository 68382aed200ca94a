"""agrilogic/planners/factory.py: the one planner dispatch (make_planner) that plan, bag plan, a
campaign trial and a replay build their planner with."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from agrilogic.errors import InputError
from agrilogic.planners.asp import AspPlanner
from agrilogic.planners.base import PLANNER_NAMES
from agrilogic.planners.factory import PlannerConfig, make_planner
from agrilogic.planners.llm import LLMOptions, LLMPlanner
from agrilogic.planners.rules import RulePlanner
from agrilogic.solver.ruleset import RuleSet
from agrilogic.verify import Verifier

ROOT = Path(__file__).resolve().parents[1]
RULES = RuleSet.load()
VERIFIER = Verifier(RULES)
#: The modules that used to dispatch on the planner's name themselves (issue #30).
DISPATCHERS = ("agrilogic/cli/plan_commands.py", "agrilogic/eval/trial/planning.py",
               "agrilogic/eval/trial/decide.py", "agrilogic/eval/replay/replanner.py")


def test_each_name_gives_its_planner_with_its_options() -> None:
    def gate(plan: object, scene: object) -> tuple[()]:
        return ()

    rules = make_planner(PlannerConfig("rules"), RULES, VERIFIER, gate)
    asp = make_planner(PlannerConfig("asp", "conservative", alternatives=2), RULES, VERIFIER)
    llm = make_planner(PlannerConfig("llm", llm=LLMOptions(decoding="choices", seed=4)), RULES, VERIFIER)
    assert isinstance(rules, RulePlanner) and rules.feasibility is gate and rules.verifier is VERIFIER
    assert isinstance(asp, AspPlanner) and asp.group == "planner_conservative" and asp.alternatives == 2
    assert isinstance(llm, LLMPlanner) and llm.options.decoding == "choices" and llm.options.seed == 4
    assert make_planner(PlannerConfig("asp", "reobserve"), RULES, VERIFIER).group == "planner"  # type: ignore[attr-defined]
    assert [make_planner(PlannerConfig(n), RULES, VERIFIER).name for n in PLANNER_NAMES] == list(PLANNER_NAMES)


def test_refusals_are_one_line_input_errors() -> None:
    with pytest.raises(InputError, match="conservative planning needs --planner asp"):
        make_planner(PlannerConfig("rules", "conservative"), RULES, VERIFIER)
    with pytest.raises(InputError, match="unknown planner 'sometimes'"):
        make_planner(PlannerConfig("sometimes"), RULES, VERIFIER)


def test_no_other_module_dispatches_on_the_planner_name() -> None:
    """The CLI, the campaign and the replay build planners only through make_planner."""
    for rel in DISPATCHERS:
        tree = ast.parse((ROOT / rel).read_text(encoding="utf-8"))
        built = [n.func.id for n in ast.walk(tree) if isinstance(n, ast.Call) and isinstance(n.func, ast.Name)
                 and n.func.id in {"RulePlanner", "AspPlanner", "LLMPlanner"}]
        assert not built, f"{rel} builds {built} itself: use agrilogic.planners.factory.make_planner"
