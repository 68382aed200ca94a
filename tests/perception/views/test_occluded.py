"""perception/views/occluded.py: what hides a fruit only the second view saw, from the first camera's depth."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np

from perception.relations.depth import DepthView
from perception.views.occluded import GEOMETRIC_SCORE, BoxedObjectJson, first_view_occluded

_spec = importlib.util.spec_from_file_location(
    "relation_scenes", Path(__file__).parents[1] / "relations" / "scenes.py")
assert _spec is not None and _spec.loader is not None
scenes = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(scenes)


def _ask(boxes: np.ndarray, view: DepthView, subjects: list[int]) -> list[tuple[int, str, int, float]]:
    """The fused scene's objects: the fruit the second view added (id 5) and the first view's leaf (id 0)."""
    objects: list[BoxedObjectJson] = [{"id": 5, "bbox": [float(v) for v in boxes[0]]},
                                      {"id": 0, "bbox": [float(v) for v in boxes[1]]}]
    return [(r["subject"], r["predicate"], r["object"], r.get("score", -1.0))
            for r in first_view_occluded(objects, ["fruit", "leaf"], view, subjects)]


def test_a_leaf_in_front_of_the_added_fruit_in_the_first_depth_occludes_it() -> None:
    view, boxes, _ = scenes.leaf_and_fruit(leaf_in_front=True)
    assert _ask(boxes, view, [5]) == [(5, "occluded", 0, GEOMETRIC_SCORE)]


def test_the_carried_box_may_hold_the_whole_fruit_the_leaf_covers() -> None:
    """The second view saw more of the fruit: its box, carried into the first image, is the whole disc,
    whose lower half the first view's leaf covers."""
    view, boxes, _ = scenes.leaf_and_fruit(leaf_in_front=True)
    whole = boxes.copy()
    whole[0] = [45.0, 35.0, 75.0, 65.0]  # the disc of r = 15 px at (60, 50)
    assert _ask(whole, view, [5]) == [(5, "occluded", 0, GEOMETRIC_SCORE)]


def test_the_same_leaf_behind_the_fruit_does_not_and_only_the_subjects_are_asked() -> None:
    view, boxes, _ = scenes.leaf_and_fruit(leaf_in_front=False)
    assert _ask(boxes, view, [5]) == []
    view, boxes, _ = scenes.leaf_and_fruit(leaf_in_front=True)
    assert _ask(boxes, view, []) == []  # no added fruit: nothing to ask
    assert _ask(boxes, view, [0]) == []  # the leaf is not hidden by the fruit
