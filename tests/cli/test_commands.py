"""agrilogic/cli/commands.py and plan_commands.py: the command handlers verify a plan once, also with --feasibility.

The motion gate is replaced by a test double (the real one is covered in tests/motion); every
solve of the verifier's rule group is counted by wrapping :meth:`RuleSet.solve`.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pytest

from agrilogic.cli import commands
from agrilogic.plan import Plan
from agrilogic.scene import Scene
from agrilogic.solver.ruleset import RuleSet
from agrilogic.violation import Violation

ROOT = Path(__file__).resolve().parents[2]
FIG4 = ROOT / "examples" / "fig4_leaf_occlusion.json"
FIG4_PLAN = ROOT / "examples" / "fig4_leaf_occlusion.plan.json"
BLOCKED = Violation("feasibility", "error", "collision_rigid", "step 1 would touch stem 9", (9,), "test-double", 1)


@pytest.fixture
def gate(monkeypatch: pytest.MonkeyPatch) -> list[tuple[Plan, Scene]]:
    """The motion gate as a double that rejects every plan's first step; records its calls."""
    calls: list[tuple[Plan, Scene]] = []

    def callback(plan: Plan, scene: Scene) -> tuple[Violation, ...]:
        calls.append((plan, scene))
        return (BLOCKED,)

    monkeypatch.setattr(commands, "feasibility_callback", lambda args: callback)
    return calls


@pytest.fixture
def verifications(monkeypatch: pytest.MonkeyPatch) -> list[str]:
    """Every solve of the ``verify`` rule group, in order."""
    seen: list[str] = []
    solve = RuleSet.solve

    def counted(self: RuleSet, group: str, *args: Any, **kwargs: Any) -> Any:
        if group == "verify":
            seen.append(group)
        return solve(self, group, *args, **kwargs)

    monkeypatch.setattr(RuleSet, "solve", counted)
    return seen


def test_plan_with_feasibility_verifies_the_rule_plan_once(
        cli: Callable[..., SimpleNamespace], gate: list[tuple[Plan, Scene]], verifications: list[str]) -> None:
    r = cli("plan", FIG4, "--feasibility", "--json")
    assert len(verifications) == 1, "the rule plan is verified once, the gate's violations merged in"
    assert len(gate) == 1 and isinstance(gate[0][0], Plan) and isinstance(gate[0][1], Scene)
    assert r.rc == 1 and r.json["verification"]["valid"] is False
    assert r.json["verification"]["violations"][-1] == BLOCKED.to_json()


def test_plan_with_feasibility_gives_what_two_verifications_gave(
        cli: Callable[..., SimpleNamespace], gate: list[tuple[Plan, Scene]]) -> None:
    """The merged verdict equals verifying again with the gate's violations as ``extra``."""
    r = cli("plan", FIG4, "--feasibility", "--json")
    verifier = commands.Verifier(RuleSet.load())
    facts = commands.build_facts(commands.load_scene(FIG4), commands.AdmissionConfig())
    again = verifier.check(facts, r.json["plan"], extra=[BLOCKED])
    assert r.json["verification"] == again.to_json()


def test_plan_without_feasibility_verifies_once(cli: Callable[..., SimpleNamespace], verifications: list[str]) -> None:
    assert cli("plan", FIG4).rc == 0
    assert len(verifications) == 1


def test_check_with_feasibility_verifies_once(
        cli: Callable[..., SimpleNamespace], gate: list[tuple[Plan, Scene]], verifications: list[str]) -> None:
    r = cli("check", FIG4, FIG4_PLAN, "--feasibility", "--json")
    assert len(verifications) == 1 and len(gate) == 1
    assert r.rc == 1 and r.json["violations"][-1] == BLOCKED.to_json()


def test_the_asp_planner_with_feasibility_verifies_its_final_plan_once(
        cli: Callable[..., SimpleNamespace], monkeypatch: pytest.MonkeyPatch, verifications: list[str]) -> None:
    monkeypatch.setattr(commands, "feasibility_callback", lambda args: lambda plan, scene: ())
    r = cli("plan", FIG4, "--planner", "asp", "--feasibility", "--json")
    assert r.rc == 0 and r.json["replans"] == []
    assert len(verifications) == 1
