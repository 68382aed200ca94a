"""One list of planner names (agrilogic/planners/base.py PLANNER_NAMES, issue #30): no other production
module spells it out, and the CLIs offer exactly it."""

from __future__ import annotations

import re
from pathlib import Path

from agrilogic.planners.base import PLANNER_NAMES

ROOT = Path(__file__).resolve().parents[1]
SPELLED = re.compile(r"""\(\s*["']rules["']\s*,\s*["']asp["']\s*,\s*["']llm["']\s*\)""")


def test_no_other_module_spells_out_the_planner_names() -> None:
    found = [str(p.relative_to(ROOT)) for p in sorted((ROOT / "agrilogic").rglob("*.py"))
             if SPELLED.search(p.read_text(encoding="utf-8"))]
    assert found == ["agrilogic/planners/base.py"]


def test_plan_and_bag_plan_offer_exactly_the_planners() -> None:
    import argparse

    from agrilogic.cli import build_parser

    def planner_choices(parser: argparse.ArgumentParser, path: list[str]) -> tuple[str, ...]:
        for name in path:
            sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
            parser = sub.choices[name]
        action = next(a for a in parser._actions if "--planner" in a.option_strings)
        return tuple(action.choices or ())

    root = build_parser()
    assert planner_choices(root, ["plan"]) == PLANNER_NAMES
    assert planner_choices(root, ["bag", "plan"]) == PLANNER_NAMES
