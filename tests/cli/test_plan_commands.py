"""agrilogic.cli.plan_commands: ``plan`` picks the planner ``--planner`` names, and ``motion``
screens a plan (the verify-once checks with the motion gate: test_commands.py)."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path
from types import SimpleNamespace

import pytest

from agrilogic.cli import build_parser
from agrilogic.cli.plan_commands import _planner
from agrilogic.errors import InputError
from agrilogic.planners.asp import AspPlanner
from agrilogic.planners.llm import LLMPlanner
from agrilogic.planners.rules import RulePlanner
from agrilogic.solver.ruleset import RuleSet
from agrilogic.verify import Verifier

ROOT = Path(__file__).resolve().parents[2]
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


def _crowded(b: SimpleNamespace, **extra: object) -> dict:
    """102 relations of equal score: 101 stems occluded by a leaf (read by no decision) sort before
    the decisive rel(900, occluded, 901), so the paper's K_rel = 100 cuts it."""
    objs = [b.obj(i, "stem") for i in range(10, 111)] + [b.leaf(200), b.fruit(900, "red"), b.leaf(901)]
    rels = [b.rel(i, "occluded", 200) for i in range(10, 111)] + [b.rel(900, "occluded", 901)]
    return b.scene(objs, rels, "crowded", **extra)


@pytest.mark.parametrize("planner", ["rules", "asp"])
def test_a_ground_truth_scene_plans_on_all_its_relations(cli: Callable[..., SimpleNamespace], b: SimpleNamespace,
                                                         write_json: Callable[..., Path], planner: str) -> None:
    truth = write_json("truth.json", _crowded(b, ground_truth=True))
    r = cli("plan", truth, "--planner", planner)
    assert r.rc == 0 and "decision: harvest target 900, cooperation yes" in r.out, r.out
    assert "gates:" not in r.out
    cut = cli("plan", truth, "--planner", planner, "--k-rel", "100")  # an explicit K_rel is honoured
    assert "decision: harvest target 900, cooperation no" in cut.out, cut.out


def test_plan_says_when_the_gates_dropped_a_relation_the_decision_reads(
        cli: Callable[..., SimpleNamespace], b: SimpleNamespace, write_json: Callable[..., Path]) -> None:
    path = write_json("plain.json", _crowded(b))
    r = cli("plan", path)
    assert r.rc == 0 and "decision: harvest target 900, cooperation no" in r.out
    notices = [line for line in r.out.splitlines() if line.startswith("gates:")]
    assert notices == ["gates: dropped rel(900,occluded,901) (over_k_rel: warning unpushed_flexible_occluder), "
                       "which this decision's rules read; --k-rel 102 keeps every relation"]
    js = cli("plan", path, "--json").json
    assert js["gates_dropped_read"] == [{"relation": "rel(900,occluded,901)", "reason": "over_k_rel",
                                         "cited_by": ["warning unpushed_flexible_occluder"]}]
    assert "gates:" not in cli("plan", path, "--k-rel", "102").out
    # a dropped relation no rule reads for this decision (the stems' occlusion) says nothing
    objs = [b.obj(i, "stem") for i in range(10, 111)] + [b.leaf(200), b.fruit(1, "red"), b.leaf(2)]
    rels = [b.rel(1, "occluded", 2)] + [b.rel(i, "occluded", 200) for i in range(10, 111)]
    quiet = cli("plan", write_json("quiet.json", b.scene(objs, rels)), "--json").json
    assert quiet["plan"]["cooperation"] is True and "gates_dropped_read" not in quiet
