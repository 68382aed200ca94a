"""What a campaign record says was observed, as typed dictionaries: the ``scene`` block (the two
scene graphs as ``scene.schema.json`` has them) and the ``second_view`` block.

Split from :mod:`agrilogic.eval.records.trial_json`, which re-exports every name here.
"""

from __future__ import annotations

from typing import NotRequired, TypedDict

from agrilogic.confidence import ConfidenceJson
from agrilogic.jsonio import JsonObject, JsonValue

ObjectJson = TypedDict("ObjectJson", {
    "id": int, "class": str, "bbox": list[float], "score": NotRequired[float],
    "attributes": NotRequired[list[str]], "depth": NotRequired[float | None],
    "center_3d": NotRequired[list[float] | None], "gt_id": NotRequired[int | None],
})
"""One object of a scene graph (``scene.schema.json``; ``gt_id``: a perceived object's ground-truth id)."""


class RelationJson(TypedDict):
    subject: int
    predicate: str
    object: int
    score: NotRequired[float]


class SceneGraphJson(TypedDict):
    """A scene graph as ``scene.schema.json`` (checked by :func:`agrilogic.scene.scene_from_json` where read)."""

    objects: list[ObjectJson]
    relations: NotRequired[list[RelationJson]]
    scene_id: NotRequired[str]
    image: NotRequired[JsonValue]
    camera: NotRequired[JsonValue]


class SceneJson(TypedDict, total=False):
    """``scene``: the observation (paths relative to the run directory) and the two scene graphs."""

    scene_id: str
    image: str | None
    depth: str | None
    ground_truth: SceneGraphJson
    predicted: SceneGraphJson | None


class ViewJson(TypedDict):
    """Where a second view came from and what it cost (``agrilogic/eval/trial/observe_view.py`` ``View.to_json``)."""

    perception: str
    source: str
    offset_m: list[float]
    image: str | None
    objects: int
    render_s: float
    perceive_s: float


class SecondViewJson(ViewJson):
    """A second view (``agrilogic/eval/trial/second_view.py`` ``SecondView.to_json``): the view and the fusion."""

    fusion: JsonObject
    seconds: float
    objects_fused: int
    relations_fused: int


class SecondViewBlockJson(SecondViewJson):
    """``second_view``: the second view, the first view's confidence check, the outcome on the fused scene."""

    first: ConfidenceJson | None  # None: --second-view always (no confidence check ran)
    outcome: str | None
