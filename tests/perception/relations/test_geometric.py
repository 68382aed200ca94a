"""perception/relations/geometric.py: relations from boxes and depth on hand-made scenes."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np

from perception.graph import default_vocab
from perception.relations.depth import DepthView
from perception.relations.geometric import GeometricConfig, first_held, holds, relation_evidence

_spec = importlib.util.spec_from_file_location("relation_scenes", Path(__file__).with_name("scenes.py"))
assert _spec is not None and _spec.loader is not None
scenes = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(scenes)
PRED = default_vocab().predicates


def _held(view: DepthView, boxes: np.ndarray, classes: list[str]) -> set[tuple[int, str, int]]:
    h = holds(relation_evidence(boxes, classes, view), PRED)
    return {(int(i), PRED[int(k)], int(j)) for i, j, k in zip(*np.nonzero(h), strict=True)}


def test_a_leaf_in_front_of_a_fruit_occludes_it() -> None:
    view, boxes, classes = scenes.leaf_and_fruit(leaf_in_front=True)
    assert boxes[0][3] - boxes[0][1] < 0.7 * (boxes[0][2] - boxes[0][0])  # the fruit's box is cut by the leaf
    got = _held(view, boxes, classes)
    assert (0, "occluded", 1) in got  # <fruit occluded leaf>
    assert (1, "in_front_of", 0) in got  # <leaf in_front_of fruit>
    assert (1, "occluded", 0) not in got and (0, "in_front_of", 1) not in got
    ev = relation_evidence(boxes, classes, view)
    assert ev.share[0, 1] > 0.3  # the lower half of the disc shows the leaf (the amodal disc extends down)


def test_the_same_leaf_behind_the_fruit_does_not_occlude_it() -> None:
    view, boxes, classes = scenes.leaf_and_fruit(leaf_in_front=False)
    got = _held(view, boxes, classes)
    assert (0, "occluded", 1) not in got
    assert (1, "in_front_of", 0) not in got
    assert (1, "occluded", 0) in got and (0, "in_front_of", 1) in got  # now the fruit hides part of the leaf


def test_near_fruits_by_their_3d_surfaces_not_their_pixels() -> None:
    depth = np.full((scenes.H, scenes.W), scenes.BACKGROUND_M)
    scenes.disc(depth, 40, 50, 12, 0.5)  # r = 2 cm at 0.5 m
    scenes.disc(depth, 66, 50, 12, 0.5)  # surfaces 2 px = 3 mm apart: near
    scenes.disc(depth, 92, 50, 12, 0.8)  # beside the second in the image, 0.3 m deeper: not near
    view = DepthView(depth, scenes.F, scenes.F, scenes.W / 2, scenes.H / 2)
    boxes = np.array([[28, 38, 52, 62], [54, 38, 78, 62], [80, 38, 104, 62]], dtype=float)
    got = _held(view, boxes, ["fruit"] * 3)
    assert {(0, "near", 1), (1, "near", 0)} <= got
    assert not {r for r in got if r[1] == "near" and 2 in (r[0], r[2])}


def test_attached_to_is_the_nearest_organ_of_the_parent_class() -> None:
    depth = np.full((scenes.H, scenes.W), scenes.BACKGROUND_M)
    scenes.disc(depth, 60, 60, 12, 0.5)
    scenes.rect(depth, 59, 30, 61, 49, 0.5)  # a pedicel down to the fruit's top
    scenes.rect(depth, 100, 10, 104, 90, 0.5)  # a stem, 4 cm away from the pedicel
    scenes.rect(depth, 10, 20, 12, 40, 0.5)  # another pedicel, far away
    view = DepthView(depth, scenes.F, scenes.F, scenes.W / 2, scenes.H / 2)
    boxes = np.array([[48, 48, 72, 72], [59, 30, 61, 49], [100, 10, 104, 90], [10, 20, 12, 40]], dtype=float)
    got = _held(view, boxes, ["fruit", "pedicel", "stem", "pedicel"])
    assert (0, "attached_to", 1) in got and (0, "attached_to", 3) not in got
    assert not {r for r in got if r[1] == "attached_to" and r[0] in (1, 3)}  # the stem is beyond 3 cm


def test_inactive_detections_take_no_part() -> None:
    view, boxes, classes = scenes.leaf_and_fruit(leaf_in_front=True)
    ev = relation_evidence(boxes, classes, view, active=[True, False])
    assert not holds(ev, PRED).any()
    assert ev.count[0, 1] == 0


def test_one_predicate_per_pair_in_ontology_order() -> None:
    held = np.zeros((2, 2, len(PRED)), bool)
    held[0, 1, PRED.index("near")] = held[0, 1, PRED.index("occluded")] = True
    out = first_held(held)
    assert out[0, 1].sum() == 1 and out[0, 1, PRED.index("occluded")]  # the gate's tie-break on the truth


def test_in_front_threshold_scales_with_the_image_width() -> None:
    cfg = GeometricConfig()
    assert cfg.in_front_min_px(320) == 4 and cfg.in_front_min_px(640) == 16


def test_a_fruit_two_thirds_hidden_by_the_leaf_that_fills_its_box_is_occluded() -> None:
    depth = np.full((scenes.H, scenes.W), scenes.BACKGROUND_M)
    scenes.disc(depth, 60, 50, 15, 0.5)  # 34 % of the disc is seen, an L-shaped rim
    scenes.rect(depth, 52, 42, 100, 90, 0.45)  # the leaf fills most of the rim's box
    view = DepthView(depth, scenes.F, scenes.F, scenes.W / 2, scenes.H / 2)
    boxes = np.array([scenes.visible_box(depth, 0.5), scenes.visible_box(depth, 0.45)])
    # the box median alone is the leaf's depth: the fruit seems level with the leaf, nothing in front
    plain = holds(relation_evidence(boxes, ["fruit", "leaf"], view, config=GeometricConfig(fruit_behind=False)), PRED)
    assert not plain[0, 1, PRED.index("occluded")]
    got = _held(view, boxes, ["fruit", "leaf"])
    assert (0, "occluded", 1) in got and (1, "in_front_of", 0) in got
