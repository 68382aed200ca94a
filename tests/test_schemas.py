"""The published JSON Schemas equal what agrilogic.schemas generates from the ontology, and the
examples validate against them."""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema
import pytest

from agrilogic.ontology import Ontology
from agrilogic.schemas import plan_schema, scene_schema

ROOT = Path(__file__).resolve().parents[1]
PUBLISHED = ROOT / "agrilogic" / "schemas"
EXAMPLES = ROOT / "examples"
PLANS = sorted(EXAMPLES.glob("*.plan.json"))
SCENES = sorted(p for p in EXAMPLES.glob("*.json") if not p.name.endswith(".plan.json"))


def _published(which: str) -> dict:
    return json.loads((PUBLISHED / f"{which}.schema.json").read_text(encoding="utf-8"))


@pytest.mark.parametrize(("which", "generate"), [("plan", plan_schema), ("scene", scene_schema)])
def test_published_equals_generated(which: str, generate: object) -> None:
    assert _published(which) == generate()  # type: ignore[operator]


@pytest.mark.parametrize("which", ["plan", "scene"])
def test_published_schema_is_a_valid_schema(which: str) -> None:
    schema = _published(which)
    jsonschema.validators.validator_for(schema).check_schema(schema)


def test_vocabulary_comes_from_the_ontology() -> None:
    onto = Ontology.load()
    plan = _published("plan")
    assert plan["properties"]["task"]["enum"] == list(onto.tasks)
    action = plan["properties"]["actions"]["items"]
    assert action["properties"]["primitive"]["enum"] == list(onto.primitives)
    assert action["properties"]["arm"]["enum"] == list(onto.arms)
    assert set(plan["required"]) == {"task", "target_id", "cooperation", "actions"}
    assert plan["additionalProperties"] is False
    scene = _published("scene")
    obj = scene["properties"]["objects"]["items"]
    assert obj["properties"]["class"]["enum"] == list(onto.classes)
    assert scene["properties"]["relations"]["items"]["properties"]["predicate"]["enum"] == list(onto.relations)
    assert "rigid" not in obj["properties"]["attributes"]["items"]["enum"]


@pytest.mark.parametrize("path", PLANS, ids=lambda p: p.name)
def test_example_plans_validate(path: Path) -> None:
    jsonschema.validate(json.loads(path.read_text()), _published("plan"))


@pytest.mark.parametrize("path", SCENES, ids=lambda p: p.name)
def test_example_scenes_validate(path: Path) -> None:
    jsonschema.validate(json.loads(path.read_text()), _published("scene"))


def test_issue_plan_example_validates() -> None:
    plan = {
        "task": "harvest",
        "target_id": 1,
        "cooperation": True,
        "actions": [
            {"primitive": "push", "arm": "secondary", "object_id": 2, "displacement": 0.08},
            {"primitive": "approach", "arm": "primary", "object_id": 1},
        ],
        "evidence": {"attributes": [[1, "ripe"]], "relations": [[1, "occluded", 2]]},
    }
    jsonschema.validate(plan, _published("plan"))
    jsonschema.validate({"task": "idle", "target_id": None, "cooperation": False, "actions": []}, _published("plan"))


@pytest.mark.parametrize(
    "plan",
    [
        {"task": "harvest", "target_id": 1, "cooperation": True, "actions": [], "extra": 1},
        {"task": "pick", "target_id": 1, "cooperation": True, "actions": []},
        {
            "task": "harvest",
            "target_id": 1,
            "cooperation": True,
            "actions": [{"primitive": "push", "arm": "left", "object_id": 2}],
        },
        {"task": "harvest", "target_id": "1", "cooperation": True, "actions": []},
        {"task": "harvest", "target_id": 1, "actions": []},
    ],
)
def test_published_plan_schema_rejects(plan: dict) -> None:
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(plan, _published("plan"))


def test_scene_schema_keeps_extras_open() -> None:
    scene = {
        "scene_id": "x",
        "image": "a.png",
        "camera": {"fx": 1.0},
        "objects": [{"id": 1, "class": "fruit", "bbox": [0, 0, 1, 1], "depth": 0.5, "note": "kept"}],
        "relations": [],
        "robot": "rb-y1",
    }
    jsonschema.validate(scene, _published("scene"))
