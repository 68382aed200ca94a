"""perception/views/occluded.py: what hides a fruit only the second view saw, from the first camera's depth."""

from __future__ import annotations

import importlib.util
from pathlib import Path
from typing import Any

import numpy as np

from perception.views.occluded import GEOMETRIC_SCORE, first_view_occluded

_spec = importlib.util.spec_from_file_location(
    "relation_scenes", Path(__file__).parents[1] / "relations" / "scenes.py")
assert _spec is not None and _spec.loader is not None
scenes = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(scenes)


def _fused(boxes: np.ndarray) -> dict[str, Any]:
    """The fused scene: the first view's leaf (id 0) and the fruit the second view added (id 5)."""
    return {"objects": [{"id": 5, "class": "fruit", "bbox": [float(v) for v in boxes[0]]},
                        {"id": 0, "class": "leaf", "bbox": [float(v) for v in boxes[1]]}],
            "relations": []}


def test_a_leaf_in_front_of_the_added_fruit_in_the_first_depth_occludes_it() -> None:
    view, boxes, _ = scenes.leaf_and_fruit(leaf_in_front=True)
    assert first_view_occluded(_fused(boxes), view, [5]) == [
        {"subject": 5, "predicate": "occluded", "object": 0, "score": GEOMETRIC_SCORE}]


def test_the_carried_box_may_hold_the_whole_fruit_the_leaf_covers() -> None:
    """The second view saw more of the fruit: its box, carried into the first image, is the whole disc,
    whose lower half the first view's leaf covers."""
    view, boxes, _ = scenes.leaf_and_fruit(leaf_in_front=True)
    whole = boxes.copy()
    whole[0] = [45.0, 35.0, 75.0, 65.0]  # the disc of r = 15 px at (60, 50)
    assert [(r["subject"], r["object"]) for r in first_view_occluded(_fused(whole), view, [5])] == [(5, 0)]


def test_the_same_leaf_behind_the_fruit_does_not_and_only_the_subjects_are_asked() -> None:
    view, boxes, _ = scenes.leaf_and_fruit(leaf_in_front=False)
    assert first_view_occluded(_fused(boxes), view, [5]) == []
    view, boxes, _ = scenes.leaf_and_fruit(leaf_in_front=True)
    assert first_view_occluded(_fused(boxes), view, []) == []  # no added fruit: nothing to ask
    assert first_view_occluded(_fused(boxes), view, [0]) == []  # the leaf is not hidden by the fruit
