"""Confidence-aware FACTs (asp/confidence.lp, agrilogic/confidence.py): re-observe, the band,
conservative asp planning, and off by default."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pytest

from agrilogic import confidence
from agrilogic.confidence import ConfidenceConfig, uncertain_facts
from agrilogic.errors import InputError
from agrilogic.facts import FactSet, build_facts
from agrilogic.gates import AdmissionConfig
from agrilogic.plan import Plan
from agrilogic.planners.asp import AspPlanner
from agrilogic.planners.rules import RulePlanner
from agrilogic.scene import load_scene, scene_from_json
from agrilogic.solver.ruleset import RuleSet
from agrilogic.verify import Verifier

ROOT = Path(__file__).resolve().parents[1]
EX = ROOT / "examples"
UNCERTAIN = EX / "uncertain_occlusion.json"
SCENES = sorted(p for p in EX.glob("*.json") if not p.name.endswith(".plan.json"))


def _facts(path: Path) -> FactSet:
    return build_facts(load_scene(str(path)), AdmissionConfig())


def _facts_raw(raw: dict[str, Any]) -> FactSet:
    return build_facts(scene_from_json(raw, "<test>"), AdmissionConfig())


def _harvest(target: int, occluder: int) -> dict[str, Any]:
    return {"task": "harvest", "target_id": target, "cooperation": True,
            "actions": [{"primitive": "push", "arm": "secondary", "object_id": occluder, "displacement": 0.08},
                        {"primitive": "approach", "arm": "primary", "object_id": target}],
            "evidence": {"attributes": [[target, "ripe"], [occluder, "flexible"]],
                         "relations": [[target, "occluded", occluder]]}}


# ---------------------------------------------------------------------------
# Which FACTs are uncertain
# ---------------------------------------------------------------------------
def test_the_uncertain_occlusion_of_the_target_is_found(rules: RuleSet) -> None:
    facts = _facts(UNCERTAIN)  # rel(1,occluded,2) scored 0.31, rel(3,occluded,4) 0.86
    assert uncertain_facts(rules, facts, Plan.from_json(_harvest(1, 2))) == ("rel(1,occluded,2)",)
    # another target's occlusion does not matter
    assert uncertain_facts(rules, facts, Plan.from_json(_harvest(3, 4))) == ()


@pytest.mark.parametrize(("band", "uncertain"), [(310, False), (311, True), (200, False), (1000, True)])
def test_the_band_is_strict(band: int, uncertain: bool) -> None:
    rules = RuleSet.load(consts=[f"confidence_band={band}"])
    found = uncertain_facts(rules, _facts(UNCERTAIN), Plan.from_json(_harvest(1, 2)))
    assert found == (("rel(1,occluded,2)",) if uncertain else ())


def test_only_critical_relations_count(rules: RuleSet) -> None:
    raw = {"scene_id": "t", "objects": [
        {"id": 1, "class": "fruit", "bbox": [0, 0, 10, 10], "score": 0.9, "attributes": ["red"]},
        {"id": 2, "class": "leaf", "bbox": [0, 0, 10, 10], "score": 0.9}],
        "relations": [{"subject": 1, "predicate": "near", "object": 2, "score": 0.1}]}
    plan = {"task": "harvest", "target_id": 1, "cooperation": False,
            "actions": [{"primitive": "approach", "arm": "primary", "object_id": 1}]}
    assert uncertain_facts(rules, _facts_raw(raw), Plan.from_json(plan)) == ()


def test_an_unknown_mode_is_an_input_error() -> None:
    with pytest.raises(InputError):
        ConfidenceConfig("paranoid")
    assert ConfidenceConfig().mode == "off"


# ---------------------------------------------------------------------------
# reobserve
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("which", ["rules", "asp"])
def test_reobserve_turns_an_uncertain_plan_into_re_observe(rules: RuleSet, verifier: Verifier, which: str) -> None:
    facts = _facts(UNCERTAIN)
    planner = RulePlanner(rules, verifier) if which == "rules" else AspPlanner(rules, verifier)
    before = planner.plan(facts)
    assert before.accepted and before.plan is not None and before.plan.target_id == 1
    after = confidence.apply(ConfidenceConfig("reobserve"), rules, facts, before)
    assert after.plan is None and after.verification is None and not after.accepted
    assert after.to_json()["outcome"] == "re-observe"
    assert after.to_json()["uncertain_facts"] == ["rel(1,occluded,2)"]
    assert after.to_json()["candidate_plan"] == before.plan_json
    out = after.to_json()
    assert out["plan"] is None and out["outcome"] == "re-observe"


def test_the_band_lets_the_same_plan_through(verifier: Verifier) -> None:
    rules = RuleSet.load(consts=["confidence_band=200"])
    facts = _facts(UNCERTAIN)
    before = RulePlanner(rules, Verifier(rules)).plan(facts)
    after = confidence.apply(ConfidenceConfig("reobserve"), rules, facts, before)
    assert after.accepted and after.plan == before.plan
    assert after.to_json()["outcome"] == "plan"


def test_reobserve_leaves_a_certain_plan_alone(rules: RuleSet, verifier: Verifier) -> None:
    facts = _facts(EX / "fig4_leaf_occlusion.json")  # its occlusion is scored 0.71
    before = RulePlanner(rules, verifier).plan(facts)
    after = confidence.apply(ConfidenceConfig("reobserve"), rules, facts, before)
    assert after.plan == before.plan and after.accepted and after.to_json()["outcome"] == "plan"


def test_reobserve_leaves_a_failed_result_alone(rules: RuleSet, verifier: Verifier) -> None:
    strict = RuleSet.load(consts=["max_actions=0"])
    facts = _facts(UNCERTAIN)
    failed = AspPlanner(strict, Verifier(strict)).plan(facts)
    assert failed.plan is None
    assert confidence.apply(ConfidenceConfig("reobserve"), rules, facts, failed) is failed


# ---------------------------------------------------------------------------
# conservative (asp only)
# ---------------------------------------------------------------------------
def test_conservative_asp_picks_the_target_with_certain_occlusion(rules: RuleSet, verifier: Verifier) -> None:
    facts = _facts(UNCERTAIN)
    result = AspPlanner(rules, verifier, group="planner_conservative").plan(facts)
    assert result.accepted and result.plan is not None
    assert result.plan.target_id == 3
    assert verifier.check(facts, result.plan).valid
    assert "45" in result.to_json()["preferences"] and "conservative" in result.to_json()["preferences"]["45"]
    assert len(result.to_json()["cost"]) == len(result.to_json()["preferences"])
    after = confidence.apply(ConfidenceConfig("conservative"), rules, facts, result)
    assert after.plan == result.plan and after.to_json()["outcome"] == "plan"


def test_conservative_re_observes_when_every_decision_is_uncertain(rules: RuleSet, verifier: Verifier) -> None:
    raw = json.loads(UNCERTAIN.read_text(encoding="utf-8"))
    raw["relations"][1]["score"] = 0.2  # now both occlusions are uncertain
    facts = _facts_raw(raw)
    result = AspPlanner(rules, verifier, group="planner_conservative").plan(facts)
    assert result.plan is not None
    after = confidence.apply(ConfidenceConfig("conservative"), rules, facts, result)
    assert after.to_json()["outcome"] == "re-observe"
    assert len(after.to_json()["uncertain_facts"]) == 1


# ---------------------------------------------------------------------------
# Off by default
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("path", SCENES, ids=lambda p: p.stem)
def test_off_changes_nothing(rules: RuleSet, verifier: Verifier, path: Path) -> None:
    facts = _facts(path)
    for planner in (RulePlanner(rules, verifier), AspPlanner(rules, verifier)):
        result = planner.plan(facts)
        assert confidence.apply(ConfidenceConfig(), rules, facts, result) is result
        assert confidence.apply(ConfidenceConfig("off"), rules, facts, result) is result


# ---------------------------------------------------------------------------
# The CLI
# ---------------------------------------------------------------------------
def _strip_time(out: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in out.items() if k != "solve_s"}


@pytest.mark.parametrize("planner", ["rules", "asp"])
def test_cli_reobserve_exits_4_listing_the_uncertain_facts(cli: Callable[..., SimpleNamespace], planner: str) -> None:
    r = cli("plan", UNCERTAIN, "--planner", planner, "--confidence", "reobserve")
    assert r.rc == 4
    assert "RE-OBSERVE" in r.out and "rel(1,occluded,2)" in r.out
    j = cli("plan", UNCERTAIN, "--planner", planner, "--confidence", "reobserve", "--json")
    assert j.rc == 4
    assert j.json["outcome"] == "re-observe" and j.json["plan"] is None
    assert j.json["uncertain_facts"] == ["rel(1,occluded,2)"]
    assert j.json["candidate_plan"]["target_id"] == 1


def test_cli_band_lets_the_plan_through(cli: Callable[..., SimpleNamespace]) -> None:
    r = cli("plan", UNCERTAIN, "--confidence", "reobserve", "-c", "confidence_band=200", "--json")
    assert r.rc == 0
    assert r.json["outcome"] == "plan" and r.json["plan"]["target_id"] == 1
    assert r.json["verification"]["valid"] is True


def test_cli_conservative_asp(cli: Callable[..., SimpleNamespace]) -> None:
    r = cli("plan", UNCERTAIN, "--planner", "asp", "--confidence", "conservative", "--json")
    assert r.rc == 0
    assert r.json["plan"]["target_id"] == 3 and r.json["outcome"] == "plan"


def test_cli_conservative_with_the_rule_planner_is_a_clean_error(cli: Callable[..., SimpleNamespace]) -> None:
    r = cli("plan", UNCERTAIN, "--planner", "rules", "--confidence", "conservative")
    assert r.rc == 2
    assert r.out == ""
    assert r.err.startswith("agrilogic: error: --confidence") and r.err.count("\n") == 1
    assert "Traceback" not in r.err


@pytest.mark.parametrize("planner", ["rules", "asp"])
def test_cli_off_by_default(cli: Callable[..., SimpleNamespace], planner: str) -> None:
    default = cli("plan", UNCERTAIN, "--planner", planner, "--json")
    off = cli("plan", UNCERTAIN, "--planner", planner, "--confidence", "off", "--json")
    assert default.rc == off.rc == 0
    assert _strip_time(default.json) == _strip_time(off.json)
    assert "outcome" not in default.json and "uncertain_facts" not in default.json
    assert default.json["plan"]["target_id"] == 1  # the uncertain decision goes ahead with confidence off
