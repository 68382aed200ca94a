"""The plan (decision schema, Eq. 21): schema violations, the typed value, candidate atoms."""

from __future__ import annotations

import copy
import json
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import clingo
import pytest

from agrilogic.errors import PlanFormatError
from agrilogic.plan import SCHEMA_RULE, VALUE_RULE, Action, Plan, schema_violations
from agrilogic.schemas import MAX_ACTIONS_SCHEMA

ROOT = Path(__file__).resolve().parents[1]
SCHEMA = json.loads((ROOT / "agrilogic" / "schemas" / "plan.schema.json").read_text())

GOOD: dict[str, Any] = {
    "task": "harvest",
    "target_id": 1,
    "cooperation": True,
    "actions": [
        {"primitive": "push", "arm": "secondary", "object_id": 2, "displacement": 0.08},
        {"primitive": "approach", "arm": "primary", "object_id": 1},
    ],
    "evidence": {"attributes": [[1, "ripe"]], "relations": [[1, "occluded", 2]]},
}


def _mutate(path: list[Any], value: Any = None, delete: bool = False) -> dict[str, Any]:
    out = copy.deepcopy(GOOD)
    node: Any = out
    for key in path[:-1]:
        node = node[key]
    if delete:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return out


def test_good_plan_has_no_schema_violation() -> None:
    assert schema_violations(GOOD) == ()
    idle = {"task": "idle", "target_id": None, "cooperation": False, "actions": []}
    assert schema_violations(idle) == ()  # evidence is optional


SCHEMA_CASES = [
    ("missing task", _mutate(["task"], delete=True), "missing_field", None, "task"),
    ("missing target_id", _mutate(["target_id"], delete=True), "missing_field", None, "target_id"),
    (
        "missing cooperation",
        _mutate(["cooperation"], delete=True),
        "missing_field",
        None,
        "cooperation",
    ),
    ("missing actions", _mutate(["actions"], delete=True), "missing_field", None, "actions"),
    (
        "missing object_id",
        _mutate(["actions", 1, "object_id"], delete=True),
        "missing_field",
        2,
        "object_id",
    ),
    ("missing arm", _mutate(["actions", 0, "arm"], delete=True), "missing_field", 1, "arm"),
    ("extra top field", _mutate(["confidence"], 0.9), "extra_field", None, "confidence"),
    ("extra action field", _mutate(["actions", 0, "force"], 3), "extra_field", 1, "force"),
    ("extra evidence field", _mutate(["evidence", "objects"], []), "extra_field", None, "objects"),
    ("task not a string", _mutate(["task"], 3), "unknown_token", None, "task"),
    ("target_id string", _mutate(["target_id"], "1"), "wrong_type", None, "target_id"),
    ("target_id bool", _mutate(["target_id"], True), "wrong_type", None, "target_id"),
    ("cooperation string", _mutate(["cooperation"], "yes"), "wrong_type", None, "cooperation"),
    ("cooperation int", _mutate(["cooperation"], 1), "wrong_type", None, "cooperation"),
    ("actions object", _mutate(["actions"], {"primitive": "push"}), "wrong_type", None, "actions"),
    ("action not object", _mutate(["actions", 0], "push 2"), "wrong_type", 1, "actions[0]"),
    ("object_id string", _mutate(["actions", 1, "object_id"], "1"), "wrong_type", 2, "object_id"),
    (
        "displacement string",
        _mutate(["actions", 0, "displacement"], "8cm"),
        "wrong_type",
        1,
        "displacement",
    ),
    (
        "displacement zero",
        _mutate(["actions", 0, "displacement"], 0),
        "out_of_range",
        1,
        "displacement",
    ),
    (
        "displacement big",
        _mutate(["actions", 0, "displacement"], 1.5),
        "out_of_range",
        1,
        "displacement",
    ),
    ("unknown task", _mutate(["task"], "pick"), "unknown_token", None, "'pick'"),
    (
        "unknown primitive",
        _mutate(["actions", 0, "primitive"], "grasp"),
        "unknown_token",
        1,
        "'grasp'",
    ),
    ("unknown arm", _mutate(["actions", 1, "arm"], "left"), "unknown_token", 2, "'left'"),
    (
        "evidence attr short",
        _mutate(["evidence", "attributes"], [[1]]),
        "wrong_length",
        None,
        "attributes",
    ),
    (
        "evidence attr long",
        _mutate(["evidence", "attributes"], [[1, "ripe", 2]]),
        None,
        None,
        "attributes",
    ),
    (
        "evidence rel long",
        _mutate(["evidence", "relations"], [[1, "occluded", 2, 3]]),
        None,
        None,
        "relations",
    ),
    (
        "evidence attr id str",
        _mutate(["evidence", "attributes"], [["1", "ripe"]]),
        "wrong_type",
        None,
        "attributes",
    ),
    (
        "evidence rel short",
        _mutate(["evidence", "relations"], [[1, "occluded"]]),
        "wrong_length",
        None,
        "relations",
    ),
    ("evidence not object", _mutate(["evidence"], []), "wrong_type", None, "evidence"),
    (
        "too many actions",
        _mutate(["actions"], [GOOD["actions"][1]] * (MAX_ACTIONS_SCHEMA + 1)),
        "too_long",
        None,
        "actions",
    ),
]


@pytest.mark.parametrize(("label", "raw", "code", "step", "fragment"), SCHEMA_CASES, ids=[c[0] for c in SCHEMA_CASES])
def test_schema_violation(label: str, raw: Any, code: str | None, step: int | None, fragment: str) -> None:
    found = schema_violations(raw)
    assert found, label
    assert all(v.category == "schema" and v.severity == "error" for v in found)
    hit = [v for v in found if code is None or v.code == code]
    assert hit, [v.code for v in found]
    v = hit[0]
    assert v.step == step
    assert fragment in v.message
    assert v.message.startswith("plan")
    assert v.rule.startswith(SCHEMA_RULE + "#/")


@pytest.mark.parametrize("raw", [None, [], "harvest", 3, True])
def test_non_object_plan_is_a_schema_violation(raw: Any) -> None:
    found = schema_violations(raw)
    assert [v.code for v in found] == ["wrong_type"]


def test_schema_rule_pointer_resolves_in_the_published_schema() -> None:
    for _label, raw, _code, _step, _frag in SCHEMA_CASES:
        for v in schema_violations(raw):
            pointer = v.rule.split("#/", 1)[1]
            node: Any = SCHEMA
            for part in pointer.split("/") if pointer else []:
                node = node[int(part)] if isinstance(node, list) else node[part]
            assert node is not None


def test_schema_violations_are_sorted_and_stable() -> None:
    raw = {"task": "pick", "cooperation": "no", "actions": [{"primitive": "grab"}]}
    a = schema_violations(raw)
    assert a == schema_violations(copy.deepcopy(raw))
    assert {v.code for v in a} >= {"unknown_token", "wrong_type", "missing_field"}


def test_from_json_and_back() -> None:
    p = Plan.from_json(GOOD)
    assert p.task == "harvest" and p.target_id == 1 and p.cooperation is True
    assert p.actions == (
        Action("push", "secondary", 2, 0.08),
        Action("approach", "primary", 1, None),
    )
    assert p.evidence_attributes == ((1, "ripe"),)
    assert p.evidence_relations == ((1, "occluded", 2),)
    assert p.to_json() == GOOD
    assert Plan.from_json(p.to_json()) == p


def test_from_json_without_evidence() -> None:
    p = Plan.from_json({"task": "idle", "target_id": None, "cooperation": False, "actions": []})
    assert p.evidence_attributes == () and p.evidence_relations == ()
    assert p.to_json()["evidence"] == {"attributes": [], "relations": []}


def test_candidate_atoms() -> None:
    atoms = {str(a) for a in Plan.from_json(GOOD).candidate_atoms()}
    assert atoms == {
        "cand_task(harvest)",
        "cand_coop(1)",
        "cand_target(1)",
        "cand_action(1,push,secondary,2)",
        "cand_displacement(1,80)",
        "cand_action(2,approach,primary,1)",
        "cand_evidence_attr(1,ripe)",
        "cand_evidence_rel(1,occluded,2)",
    }


def test_candidate_atoms_idle_and_odd_tokens() -> None:
    raw = {
        "task": "idle",
        "target_id": None,
        "cooperation": False,
        "actions": [],
        "evidence": {"attributes": [[3, "Very Ripe"]], "relations": [[3, "hidden-by", 4]]},
    }
    atoms = Plan.from_json(raw).candidate_atoms()
    text = {str(a) for a in atoms}
    assert "cand_coop(0)" in text
    assert not any(a.startswith("cand_target") for a in text)
    # tokens that are not ASP constants become strings, never a syntax error
    ev = [a for a in atoms if a.name == "cand_evidence_attr"][0]
    assert ev.arguments[1].type == clingo.SymbolType.String
    assert ev.arguments[1].string == "Very Ripe"


def test_displacement_rounds_to_millimetres(b: SimpleNamespace) -> None:
    raw = b.plan("harvest", 1, True, [b.push(2, 0.0804), b.approach(1)])
    atoms = {str(a) for a in Plan.from_json(raw).candidate_atoms()}
    assert "cand_displacement(1,80)" in atoms
    no_disp = b.plan("harvest", 1, True, [b.push(2, None), b.approach(1)])
    assert not any(a.startswith("cand_displacement") for a in map(str, Plan.from_json(no_disp).candidate_atoms()))


def test_example_plans_are_schema_valid() -> None:
    for p in sorted((ROOT / "examples").glob("*.plan.json")):
        assert schema_violations(json.loads(p.read_text())) == (), p


# ---------------------------------------------------------------------------
# What JSON Schema cannot see (issue #16): NaN, control characters, depth
# ---------------------------------------------------------------------------
@pytest.mark.parametrize(("field", "value", "where"), [
    ("displacement", float("nan"), "plan.actions[0].displacement: NaN is not a number"),
    ("target_id", float("nan"), "plan.target_id: NaN is not a number"),
    ("token", "ripe\x00", "plan.evidence.attributes[0][1]: string contains a NUL character"),
    ("token", "ripe\x1b", "plan.evidence.attributes[0][1]: string contains a control character"),
    ("token", "\ud800", "plan.evidence.attributes[0][1]: string contains a lone surrogate"),
])
def test_nan_and_control_characters_are_wrong_type(b: SimpleNamespace, field: str, value: Any, where: str) -> None:
    raw = b.plan("harvest", 1, True, [b.push(2), b.approach(1)], attrs=[(1, "ripe")])
    if field == "displacement":
        raw["actions"][0]["displacement"] = value
    elif field == "target_id":
        raw["target_id"] = value
    else:
        raw["evidence"]["attributes"][0][1] = value
    found = schema_violations(raw)
    assert [(v.code, v.rule) for v in found] == [("wrong_type", VALUE_RULE)]
    assert found[0].message.startswith(where)
    assert found[0].step == (1 if field == "displacement" else None)


def test_infinity_is_out_of_range(b: SimpleNamespace) -> None:
    raw = b.plan("harvest", 1, True, [b.push(2, float("inf")), b.approach(1)])
    assert [v.code for v in schema_violations(raw)] == ["out_of_range"]


def test_a_plan_nested_past_the_bound_is_one_violation_without_recursing(b: SimpleNamespace) -> None:
    deep: list[Any] = []
    for _ in range(10_000):
        deep = [deep]
    found = schema_violations({**b.plan("idle", None, False, []), "actions": deep})
    assert len(found) == 1 and found[0].code == "wrong_type" and "nested deeper than 32" in found[0].message


def test_a_token_that_looks_like_asp_stays_one_escaped_string(b: SimpleNamespace) -> None:
    raw = b.plan("harvest", 1, False, [b.approach(1)], attrs=[(1, 'ripe). obj(99,fruit). "%')])
    atom = [a for a in Plan.from_json(raw).candidate_atoms() if a.name == "cand_evidence_attr"][0]
    assert str(atom) == 'cand_evidence_attr(1,"ripe). obj(99,fruit). \\"%")'
    assert clingo.parse_term(str(atom)) == atom


def test_a_nul_token_never_reaches_clingo(b: SimpleNamespace) -> None:
    plan = Plan("harvest", 1, False, (Action("approach", "primary", 1),), evidence_attributes=((1, "ripe\x00x"),))
    with pytest.raises(PlanFormatError, match="NUL"):
        plan.candidate_atoms()
