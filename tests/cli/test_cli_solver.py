"""The CLI of the solver-backed features: plan --planner asp [--alternatives N] [--json],
explain --minimal / --fix [--json], why, and their help texts."""

from __future__ import annotations

import argparse
import json
from collections.abc import Callable
from pathlib import Path
from types import SimpleNamespace

import pytest

from agrilogic.cli import build_parser

ROOT = Path(__file__).resolve().parents[2]
EX = ROOT / "examples"
RIGID = EX / "harvest_rigid_stem.json"
FIG4 = EX / "fig4_leaf_occlusion.json"
HALLUCINATED = EX / "fig4_hallucinated.plan.json"
VALID_PLAN = EX / "fig4_leaf_occlusion.plan.json"
Cli = Callable[..., SimpleNamespace]


# ---------------------------------------------------------------------------
# plan --planner asp
# ---------------------------------------------------------------------------
def test_plan_asp_json_shape(cli: Cli) -> None:
    r = cli("plan", RIGID, "--planner", "asp", "--json")
    assert r.rc == 0 and r.err == ""
    out = r.json
    assert {"planner", "plan", "verification", "cost", "alternatives", "preferences"} <= set(out)
    assert out["planner"] == "asp"
    assert set(out["verification"]) == {"valid", "hallucination", "violations"}
    assert out["verification"]["valid"] is True
    assert set(out["plan"]) == {"task", "target_id", "cooperation", "actions", "evidence"}
    assert all(isinstance(c, int) for c in out["cost"]) and len(out["cost"]) == len(out["preferences"])
    assert list(out["preferences"]) == sorted(out["preferences"], key=int, reverse=True)
    assert out["alternatives"] == []
    # the same base shape as the rule planner's
    base = cli("plan", RIGID, "--json").json
    assert {"planner", "plan", "verification"} <= set(base)
    assert set(base["plan"]) == set(out["plan"]) and set(base["verification"]) == set(out["verification"])


def test_plan_asp_alternatives(cli: Cli) -> None:
    r = cli("plan", RIGID, "--planner", "asp", "--alternatives", "2", "--json")
    assert r.rc == 0
    alts = r.json["alternatives"]
    assert len(alts) == 2
    assert all(set(a) == {"plan", "cost"} for a in alts)
    costs = [r.json["cost"]] + [a["cost"] for a in alts]
    assert costs == sorted(costs)
    decisions = [json.dumps([p["task"], p["target_id"], p["cooperation"], p["actions"]])
                 for p in [r.json["plan"]] + [a["plan"] for a in alts]]
    assert len(set(decisions)) == 3
    text = cli("plan", RIGID, "--planner", "asp", "--alternatives", "2")
    assert text.rc == 0
    assert "alternative 1: harvest target 1" in text.out and "alternative 2: harvest target 3" in text.out
    assert "optimisation cost (priority 60 > 50 > 44 > 43 > 42 > 41 > 40 > 30 > 10 > 0)" in text.out


def test_plan_asp_text(cli: Cli) -> None:
    r = cli("plan", RIGID, "--planner", "asp")
    assert r.rc == 0
    assert r.out.splitlines()[:4] == [
        "planner: asp", "decision: harvest target 3, cooperation yes",
        "  1. push     secondary  object 4  (0.080 m)", "  2. approach primary    object 3"]
    assert "verification: valid" in r.out


def test_plan_asp_without_a_valid_plan_exits_1(cli: Cli) -> None:
    r = cli("plan", RIGID, "--planner", "asp", "-c", "max_actions=0")
    assert r.rc == 1
    assert "no plan: no valid plan exists" in r.out
    j = cli("plan", RIGID, "--planner", "asp", "-c", "max_actions=0", "--json")
    assert j.rc == 1 and j.json["plan"] is None and "no valid plan" in j.json["failure"]["reason"]


def test_plan_asp_idle(cli: Cli) -> None:
    r = cli("plan", EX / "idle_nothing.json", "--planner", "asp", "--json", "--alternatives", "3")
    assert r.rc == 0 and r.json["plan"]["task"] == "idle" and r.json["alternatives"] == []


# ---------------------------------------------------------------------------
# explain --minimal / --fix
# ---------------------------------------------------------------------------
def test_explain_fix_json_is_exactly_fix_cost_diff(cli: Cli) -> None:
    r = cli("explain", FIG4, HALLUCINATED, "--fix", "--json")
    assert r.rc == 1
    assert set(r.json) == {"fix", "cost", "diff"}
    assert r.json["cost"] == 6
    assert set(r.json["fix"]) == {"task", "target_id", "cooperation", "actions", "evidence"}
    assert all(set(d) == {"field", "from", "to"} for d in r.json["diff"])
    valid = cli("explain", FIG4, VALID_PLAN, "--fix", "--json")
    assert valid.rc == 0 and valid.json["cost"] == 0 and valid.json["diff"] == []


def test_explain_minimal_json(cli: Cli) -> None:
    r = cli("explain", FIG4, HALLUCINATED, "--minimal", "--json")
    assert r.rc == 1
    assert set(r.json) == {"core", "atoms", "violations"}
    assert r.json["core"] == ["step 2: push secondary object 9"]
    assert r.json["atoms"] == ["cand_action(2,push,secondary,9)"]
    assert [v["code"] for v in r.json["violations"]] == ["unknown_action_object"]
    assert r.json["violations"][0]["rule"].startswith("asp/verify/fact.lp:")
    valid = cli("explain", FIG4, VALID_PLAN, "--minimal", "--json")
    assert valid.rc == 0 and valid.json == {"core": [], "atoms": [], "violations": []}


def test_explain_minimal_and_fix_json(cli: Cli) -> None:
    r = cli("explain", FIG4, HALLUCINATED, "--minimal", "--fix", "--json")
    assert r.rc == 1
    assert set(r.json) == {"minimal", "fix", "cost", "diff"}
    assert set(r.json["minimal"]) == {"core", "atoms", "violations"}


def test_explain_minimal_fix_text(cli: Cli) -> None:
    r = cli("explain", FIG4, HALLUCINATED, "--minimal", "--fix")
    assert r.rc == 1
    assert "minimal core: these claims cannot hold together with the FACTs and rules:" in r.out
    assert "  - step 2: push secondary object 9" in r.out
    assert "(asp/verify/fact.lp:" in r.out
    assert "nearest valid plan (edit cost 6):" in r.out
    assert '  evidence.relations: [1, "occluded", 9] -> null' in r.out
    valid = cli("explain", FIG4, VALID_PLAN, "--minimal", "--fix")
    assert valid.rc == 0
    assert "minimal core: none (the plan's claims hold together)" in valid.out
    assert "nearest valid plan: the plan itself (edit cost 0)" in valid.out


def test_explain_deep_on_a_schema_invalid_plan(cli: Cli) -> None:
    r = cli("explain", FIG4, "-", "--minimal", "--fix", "--json", stdin='{"task": "harvest"}')
    assert r.rc == 1
    assert r.json == {"minimal": {"core": [], "atoms": [], "violations": []}, "fix": None, "cost": None, "diff": []}
    t = cli("explain", FIG4, "-", "--minimal", "--fix", stdin='{"task": "harvest"}')
    assert "fails its JSON Schema" in t.out


def test_explain_without_deep_options_keeps_its_json(cli: Cli) -> None:
    r = cli("explain", FIG4, HALLUCINATED, "--json")
    assert r.rc == 1
    assert not {"fix", "core", "minimal"} & set(r.json)


# ---------------------------------------------------------------------------
# why
# ---------------------------------------------------------------------------
def test_why_cli(cli: Cli) -> None:
    r = cli("why", RIGID, "--task", "harvest", "--target", "1")
    assert r.rc == 0
    assert "[preference] preference 40" in r.out and "rule at asp/planner.lp:" in r.out
    j = cli("why", RIGID, "--task", "harvest", "--target", "2", "--json")
    assert j.rc == 0
    assert j.json["reasons"][0]["code"] == "target_wrong_class"
    assert j.json["reasons"][0]["rules"][0].startswith("asp/verify/precondition.lp:")
    chosen = cli("why", RIGID, "--task", "harvest", "--target", "3", "--json")
    assert chosen.json["chosen_by_asp_planner"] is True and chosen.json["reasons"] == []


def test_why_bad_task_is_exit_2(cli: Cli) -> None:
    r = cli("why", RIGID, "--task", "weed", "--target", "1")
    assert r.rc == 2 and r.out == ""
    assert r.err.startswith("agrilogic: error: --task") and r.err.count("\n") == 1


def test_why_needs_a_task(cli: Cli) -> None:
    assert cli("why", RIGID).rc == 2


# ---------------------------------------------------------------------------
# Help texts
# ---------------------------------------------------------------------------
def _options(command: str) -> dict[str, argparse.Action]:
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return {s: a for a in sub.choices[command]._actions for s in a.option_strings}


@pytest.mark.parametrize(("command", "option", "words"), [
    ("plan", "--planner", ["rules"]),
    ("plan", "--alternatives", ["next-best"]),
    ("plan", "--confidence", ["reobserve", "conservative", "exit 4", "confidence_band"]),
    ("plan", "--json", ["JSON"]),
    ("explain", "--minimal", ["smallest", "claims"]),
    ("explain", "--fix", ["nearest valid plan", "task > target > cooperation > action"]),
    ("explain", "--json", ["JSON"]),
    ("why", "--task", ["harvest", "idle"]),
    ("why", "--target", ["target"]),
    ("why", "--json", ["JSON"]),
])
def test_every_solver_option_has_help(command: str, option: str, words: list[str]) -> None:
    action = _options(command)[option]
    assert action.help and action.help.strip()
    for w in words:
        assert w in action.help


@pytest.mark.parametrize(("command", "shown"), [
    ("plan", ["--planner", "--alternatives N", "--confidence", "asp planner"]),
    ("explain", ["--minimal", "--fix"]),
    ("why", ["--task TASK", "--target TARGET"]),
])
def test_help_output(cli: Cli, command: str, shown: list[str]) -> None:
    r = cli(command, "--help")
    assert r.rc == 0
    for s in shown:
        assert s in r.out
    assert "4 re-observe" in " ".join(r.out.split())
