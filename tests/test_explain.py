"""Explanations for people: grouped by category, the rule text and location, the FACT that
triggered a check or the one that is missing; the supporting FACTs when the plan is valid."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import pytest

from agrilogic.explain import explain
from agrilogic.facts import FactSet
from agrilogic.verify import Verifier

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def facts(b: SimpleNamespace) -> FactSet:
    return b.facts_of(
        b.scene(
            [b.fruit(1, "red"), b.leaf(2), b.obj(3, "stem"), b.fruit(4, "green")],
            [b.rel(1, "occluded", 2), b.rel(4, "occluded", 3)],
            scene_id="explain-s",
        )
    )


GOOD = {
    "task": "harvest",
    "target_id": 1,
    "cooperation": True,
    "actions": [
        {"primitive": "push", "arm": "secondary", "object_id": 2, "displacement": 0.08},
        {"primitive": "approach", "arm": "primary", "object_id": 1},
    ],
    "evidence": {"attributes": [[1, "ripe"], [2, "flexible"]], "relations": [[1, "occluded", 2]]},
}
BAD = {
    "task": "harvest",
    "target_id": 4,
    "cooperation": False,
    "actions": [
        {"primitive": "approach", "arm": "primary", "object_id": 4},
        {"primitive": "push", "arm": "secondary", "object_id": 9},
    ],
    "evidence": {"attributes": [[4, "ripe"]], "relations": []},
}


def _rule_line(rule: str) -> str:
    file, line = rule.rsplit(":", 1)
    return (ROOT / file).read_text().splitlines()[int(line) - 1]


def test_valid_plan_lists_supporting_facts(verifier: Verifier, facts: FactSet) -> None:
    e = explain(verifier, facts, GOOD)
    assert e.result.valid and e.items == ()
    text = e.to_text()
    assert text.splitlines()[0] == "scene explain-s: plan is VALID (0 errors, 0 warnings)"
    assert "the plan rests on these FACTs:" in text
    for fact in ("attr(1,ripe)", "obj(1,fruit)", "rel(1,occluded,2)", "attr(2,flexible)"):
        assert fact in text
    js = e.to_json()
    assert js["valid"] is True and js["categories"] == {}
    assert {"claim": "target", "fact": "attr(1,ripe)"} in js["support"]
    assert {"claim": "step(1)", "fact": "rel(1,occluded,2)"} in js["support"]


def test_invalid_plan_grouped_by_category(verifier: Verifier, facts: FactSet) -> None:
    e = explain(verifier, facts, BAD)
    text = e.to_text()
    assert text.startswith("scene explain-s: plan is INVALID (")
    assert "hallucination" in text.splitlines()[0]
    headers = [ln for ln in text.splitlines() if ln.startswith("== ")]
    assert headers == ["== fact ==", "== precondition ==", "== sequence =="]
    # each violation sits under its own category header
    section = None
    for line in text.splitlines():
        if line.startswith("== "):
            section = line.strip("= ")
        elif line.startswith("- ["):
            code = line.split("] ", 1)[1].split(":", 1)[0]
            info = verifier.rules.checks()[code]
            assert info.category == section, (code, section)
    assert "the plan rests on these FACTs" not in text


def test_missing_fact_and_rule_text(verifier: Verifier, facts: FactSet) -> None:
    e = explain(verifier, facts, BAD)
    by_code = {i.violation.code: i for i in e.items}
    item = by_code["target_missing_attribute"]
    assert item.missing_fact == "attr(4,ripe)"
    assert item.present_fact is None
    assert item.rule_text.splitlines()[0] == _rule_line(item.violation.rule)
    assert "violation(target_missing_attribute" in item.rule_text
    assert "obj(4,fruit)" in item.object_facts and "attr(4,unripe)" in item.object_facts
    text = e.to_text()
    assert f"rule at {item.violation.rule}:" in text
    assert "missing FACT: attr(4,ripe)" in text
    # evidence that is not a FACT
    assert by_code["evidence_attr_not_fact"].missing_fact == "attr(4,ripe)"
    # an unknown object is named as such
    unknown = by_code["unknown_action_object"]
    assert "(no object 9)" in unknown.object_facts


def test_triggering_fact_of_a_warning(verifier: Verifier, facts: FactSet) -> None:
    thin = {
        "task": "thin",
        "target_id": 4,
        "cooperation": False,
        "actions": [{"primitive": "approach", "arm": "primary", "object_id": 4}],
    }
    e = explain(verifier, facts, thin)
    assert e.result.valid
    (item,) = e.items
    assert item.violation.code == "rigid_occluder"
    assert item.present_fact == "rel(4,occluded,3)" and item.missing_fact is None
    text = e.to_text()
    assert "[warning] rigid_occluder" in text
    assert "triggered by FACT: rel(4,occluded,3)" in text
    assert "plan is VALID (0 errors, 1 warnings)" in text


def test_schema_violation_explained(verifier: Verifier, facts: FactSet) -> None:
    e = explain(verifier, facts, {"task": "pick"})
    assert not e.result.valid
    assert set(e.to_json()["categories"]) == {"schema"}
    assert "== schema ==" in e.to_text()
    assert all(i.rule_text == "" for i in e.items)


def test_json_items(verifier: Verifier, facts: FactSet) -> None:
    js = explain(verifier, facts, BAD).to_json()
    assert set(js) == {"scene_id", "valid", "hallucination", "categories", "support"}
    assert js["scene_id"] == "explain-s" and js["valid"] is False and js["hallucination"] is True
    for cat, items in js["categories"].items():
        for item in items:
            assert item["category"] == cat
            assert {"rule_text", "missing_fact", "triggering_fact", "object_facts", "code", "rule"} <= set(item)


def test_explain_reuses_a_given_result(verifier: Verifier, facts: FactSet) -> None:
    result = verifier.check(facts, BAD)
    e = explain(verifier, facts, BAD, result)
    assert e.result is result


def test_explain_does_not_decide(verifier: Verifier, facts: FactSet) -> None:
    """The verdict is the verifier's: explain only lays it out."""
    for plan in (GOOD, BAD):
        result = verifier.check(facts, plan)
        e = explain(verifier, facts, plan)
        assert e.result.to_json() == result.to_json()
        assert [i.violation for i in e.items] == list(result.violations)
