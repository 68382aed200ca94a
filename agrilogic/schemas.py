"""JSON Schemas of the two inputs, generated from the ontology.

The published copies live in ``agrilogic/schemas/`` (``agrilogic schema plan|scene``
prints them); a test keeps them equal to what this module generates, so the
vocabulary has one source: ``ontology/greenhouse.yaml``.
"""

from __future__ import annotations

from agrilogic.jsonio import JsonObject
from agrilogic.ontology import Ontology

DRAFT = "http://json-schema.org/draft-07/schema#"
#: Hard bound on the action list, so a generated plan always ends (grammar bound too).
MAX_ACTIONS_SCHEMA = 16
#: Hard bound on each evidence list.
MAX_EVIDENCE_SCHEMA = 32


def plan_schema(onto: Ontology | None = None) -> JsonObject:
    """The decision schema pi^(s) = (tau, v*, kappa, A) of Eq. (21)."""
    onto = onto or Ontology.load()
    object_id: JsonObject = {"type": "integer", "minimum": -(2**31), "maximum": 2**31 - 1}
    action: JsonObject = {
        "type": "object",
        "additionalProperties": False,
        "required": ["primitive", "arm", "object_id"],
        "properties": {
            "primitive": {"enum": list(onto.primitives)},
            "arm": {"enum": list(onto.arms)},
            "object_id": object_id,
            "displacement": {
                "type": "number", "exclusiveMinimum": 0, "maximum": 1.0,
                "description": "push displacement alpha of Eq. (28), metres",
            },
        },
    }
    return {
        "$schema": DRAFT,
        "$id": "https://agrilogic.dev/schemas/plan.schema.json",
        "title": "agrilogic plan (decision schema, Eq. 21)",
        "type": "object",
        "additionalProperties": False,
        "required": ["task", "target_id", "cooperation", "actions"],
        "properties": {
            "task": {"enum": list(onto.tasks)},
            "target_id": {**object_id, "type": ["integer", "null"]},
            "cooperation": {"type": "boolean"},
            "actions": {"type": "array", "items": action, "maxItems": MAX_ACTIONS_SCHEMA},
            "evidence": {
                "type": "object",
                "additionalProperties": False,
                "properties": {
                    "attributes": {
                        "type": "array", "maxItems": MAX_EVIDENCE_SCHEMA,
                        "items": {"type": "array", "items": [object_id, {"type": "string"}],
                                  "additionalItems": False, "minItems": 2},
                    },
                    "relations": {
                        "type": "array", "maxItems": MAX_EVIDENCE_SCHEMA,
                        "items": {"type": "array",
                                  "items": [object_id, {"type": "string"}, object_id],
                                  "additionalItems": False, "minItems": 3},
                    },
                },
            },
        },
    }


def scene_schema(onto: Ontology | None = None) -> JsonObject:
    """The scene graph input. Extra keys are allowed and kept for later stages."""
    onto = onto or Ontology.load()
    score: JsonObject = {"type": "number", "minimum": 0, "maximum": 1}
    return {
        "$schema": DRAFT,
        "$id": "https://agrilogic.dev/schemas/scene.schema.json",
        "title": "agrilogic scene graph",
        "type": "object",
        "required": ["objects"],
        "properties": {
            "scene_id": {"type": "string", "minLength": 1},
            "image": {"type": "string"},
            "ground_truth": {"type": "boolean",
                             "description": "true: the scene is ground truth, not a perception output (a "
                                            "simulator bundle's scene.json says so); the admission gates keep "
                                            "every relation unless --k-rel is given"},
            "camera": {
                "type": "object",
                "description": "intrinsics in pixels, T_base_camera a 4x4 homogeneous transform in metres",
                "properties": {
                    "width": {"type": "integer"}, "height": {"type": "integer"},
                    "fx": {"type": "number"}, "fy": {"type": "number"},
                    "cx": {"type": "number"}, "cy": {"type": "number"},
                    "T_base_camera": {"type": "array", "items": {"type": "array", "items": {"type": "number"}}},
                },
            },
            "objects": {
                "type": "array",
                "items": {
                    "type": "object",
                    "required": ["id", "class", "bbox"],
                    "properties": {
                        "id": {"type": "integer", "minimum": -(2**31), "maximum": 2**31 - 1},
                        "class": {"enum": list(onto.classes)},
                        "bbox": {"type": "array", "items": {"type": "number", "minimum": 0, "maximum": 32767},
                                 "minItems": 4, "maxItems": 4,
                                 "description": "[x1, y1, x2, y2] pixels, x2 > x1, y2 > y1"},
                        "score": score,
                        "attributes": {"type": "array", "items": {"enum": list(onto.input_attribute_tokens)}},
                        "depth": {"type": ["number", "null"], "description": "metres along the optical axis"},
                        "center_3d": {"type": "array", "items": {"type": "number"}, "minItems": 3,
                                      "maxItems": 3, "description": "metres, camera frame"},
                    },
                },
            },
            "relations": {
                "type": "array",
                "items": {
                    "type": "object",
                    "additionalProperties": False,
                    "required": ["subject", "predicate", "object"],
                    "properties": {
                        "subject": {"type": "integer"},
                        "predicate": {"enum": list(onto.relations)},
                        "object": {"type": "integer"},
                        "score": score,
                    },
                },
            },
        },
    }
