"""Confidence-aware FACTs in campaigns (agrilogic.confidence.assess): the same policy module and
confidence.lp check as 'agrilogic plan --confidence'."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from agrilogic.confidence import REOBSERVE, assess, check_modes, planner_group
from agrilogic.errors import InputError
from agrilogic.facts import FactSet, build_facts
from agrilogic.gates import AdmissionConfig
from agrilogic.plan import Plan
from agrilogic.planners.asp import AspPlanner
from agrilogic.planners.rules import RulePlanner
from agrilogic.scene import scene_from_json
from agrilogic.solver.ruleset import RuleSet
from agrilogic.verify import Verifier

ROOT = Path(__file__).resolve().parents[1]
RULES = RuleSet.load()


def uncertain_scene() -> FactSet:
    """examples/uncertain_occlusion.json: the target's occluding leaf is scored below the band."""
    raw = json.loads((ROOT / "examples" / "uncertain_occlusion.json").read_text(encoding="utf-8"))
    return build_facts(scene_from_json(raw, "uncertain"), AdmissionConfig())


def rule_plan(facts: FactSet) -> Plan:
    _, plan = RulePlanner(RULES, Verifier(RULES)).decide(facts)
    return plan  # typed: no Plan.from_json of a dict in the check


def test_off_checks_nothing() -> None:
    facts = uncertain_scene()
    assert assess("off", "rules", RULES, facts, rule_plan(facts), True) is None


def test_a_plan_resting_on_an_uncertain_fact_is_withheld() -> None:
    facts = uncertain_scene()
    plan = rule_plan(facts)
    out = assess("reobserve", "rules", RULES, facts, plan, True)
    assert out is not None and out.withheld and out.outcome == REOBSERVE
    assert out.uncertain_facts == ("rel(1,occluded,2)",) and out.candidate_plan == plan.to_json()
    assert out.to_json()["candidate_plan"]["target_id"] == plan.target_id
    assert out.planning == "standard"


def test_the_band_decides_what_is_uncertain() -> None:
    facts = uncertain_scene()
    lenient = RuleSet.load([], ["confidence_band=0"])
    out = assess("reobserve", "rules", lenient, facts, rule_plan(facts), True)
    assert out is not None and out.outcome == "plan" and not out.withheld and out.candidate_plan is None


def test_only_a_plan_that_would_be_executed_is_checked() -> None:
    facts = uncertain_scene()
    infeasible = assess("reobserve", "rules", RULES, facts, rule_plan(facts), False)
    failed = assess("reobserve", "asp", RULES, facts, None, True)
    assert infeasible is not None and infeasible.outcome is None and not infeasible.withheld
    assert failed is not None and failed.outcome is None


def test_conservative_planning_avoids_the_uncertain_decision() -> None:
    facts = uncertain_scene()
    verifier = Verifier(RULES)
    standard = AspPlanner(RULES, verifier, group=planner_group("reobserve", "asp")).plan(facts).plan
    careful = AspPlanner(RULES, verifier, group=planner_group("conservative", "asp")).plan(facts).plan
    assert standard is not None and careful is not None
    assert assess("reobserve", "asp", RULES, facts, standard, True).withheld  # type: ignore[union-attr]
    out = assess("conservative", "asp", RULES, facts, careful, True)
    assert out is not None and out.outcome == "plan" and out.planning == "conservative"
    assert careful.target_id != standard.target_id


def test_groups_and_refusals() -> None:
    assert planner_group("conservative", "asp") == "planner_conservative"
    assert planner_group("conservative", "llm") == planner_group("reobserve", "asp") == "planner"
    check_modes("reobserve", ["rules", "asp"])
    check_modes("conservative", ["asp", "llm"])
    with pytest.raises(InputError, match="conservative planning needs --planner asp"):
        check_modes("conservative", ["rules", "asp"])
    with pytest.raises(InputError, match="unknown mode"):
        check_modes("sometimes", ["asp"])


def test_the_record_keeps_the_plan_as_written() -> None:
    facts = uncertain_scene()
    plan = rule_plan(facts)
    written = {"task": plan.task, **plan.to_json()}  # e.g. the language model's key order
    out = assess("reobserve", "llm", RULES, facts, plan, True, written)
    assert out is not None and out.candidate_plan == written and list(out.to_json()["candidate_plan"]) == list(written)
