"""agrilogic.plan_commands: ``plan`` picks the planner ``--planner`` names, and ``motion``
screens a plan (the verify-once checks with the motion gate: test_commands.py)."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path
from types import SimpleNamespace

import pytest

from agrilogic.cli import build_parser
from agrilogic.errors import InputError
from agrilogic.plan_commands import _planner
from agrilogic.planners.asp import AspPlanner
from agrilogic.planners.llm import LLMPlanner
from agrilogic.planners.rules import RulePlanner
from agrilogic.ruleset import RuleSet
from agrilogic.verify import Verifier

ROOT = Path(__file__).resolve().parents[1]
FIG4 = ROOT / "examples" / "fig4_leaf_occlusion.json"


def _args(*argv: str) -> argparse.Namespace:
    return build_parser().parse_args(["plan", str(FIG4), *argv])


@pytest.mark.parametrize("name, kind", [("rules", RulePlanner), ("asp", AspPlanner), ("llm", LLMPlanner)])
def test_the_planner_named(name: str, kind: type) -> None:
    rules = RuleSet.load()
    assert isinstance(_planner(_args("--planner", name), rules, Verifier(rules)), kind)


def test_conservative_planning_needs_the_asp_planner() -> None:
    rules = RuleSet.load()
    with pytest.raises(InputError, match="--planner asp"):
        _planner(_args("--confidence", "conservative"), rules, Verifier(rules))
    planner = _planner(_args("--planner", "asp", "--confidence", "conservative"), rules, Verifier(rules))
    assert isinstance(planner, AspPlanner)


def test_plan_prints_the_accepted_plan(cli: Callable[..., SimpleNamespace]) -> None:
    r = cli("plan", FIG4, "--json")
    assert r.rc == 0 and r.json["verification"]["valid"] is True
