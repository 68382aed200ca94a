"""Index-form scene graphs and their conversions to and from the core format."""

from __future__ import annotations

import numpy as np
import pytest

from agrilogic.errors import InputError
from agrilogic.scene import scene_from_json
from perception.graph import GroundTruth, Prediction, default_vocab, ground_truth, merge_pairs, scene_json

V = default_vocab()
SCENE = {"scene_id": "s", "image": "s.png", "objects": [
    {"id": 4, "class": "fruit", "bbox": [0, 0, 10, 10], "attributes": ["red"]},
    {"id": 9, "class": "leaf", "bbox": [5, 0, 20, 10]}],
    "relations": [{"subject": 4, "predicate": "occluded", "object": 9}]}


def test_ground_truth_from_a_core_scene():
    gt = ground_truth(SCENE)
    assert gt.object_ids == (4, 9) and gt.image == "s.png"
    assert gt.labels.tolist() == [V.class_index("fruit"), V.class_index("leaf")]
    assert gt.colours.tolist() == [V.colour_index("red"), -1]
    assert gt.relations.tolist() == [[0, 1, V.predicate_index("occluded")]]
    with pytest.raises(ValueError):
        gt.boxes[0, 0] = 1.0  # read-only


def test_prediction_to_core_scene_takes_the_argmax_and_colours_fruit_only():
    scores = np.zeros((3, len(V.predicates)))
    scores[0, V.predicate_index("near")] = 0.4
    scores[1, V.predicate_index("occluded")] = 0.7
    scores[2, V.predicate_index("near")] = 0.9
    pred = Prediction("s", [[0, 0, 10, 10], [5, 0, 20, 10]], [0, 1], [0.9, 0.8], [[0, 1], [0, 1], [1, 0]], scores,
                      colour_scores=np.array([[0.1, 0.8, 0.1], [0.9, 0.05, 0.05]]))
    raw = scene_json(pred, image="s.png", object_ids=(4, 9))
    scene = scene_from_json(raw)
    assert [o.attributes for o in scene.objects] == [("green",), ()]
    assert [(r.subject, r.predicate, r.object, r.score) for r in scene.relations] == [
        (4, "occluded", 9, 0.7), (9, "near", 4, 0.9)]


def test_merge_and_checks():
    pairs, rows = merge_pairs(np.array([[1, 0], [0, 1], [1, 0]]), np.array([[0.1, 0.5], [0.3, 0.0], [0.4, 0.2]]))
    assert pairs.tolist() == [[0, 1], [1, 0]] and rows.tolist() == [[0.3, 0.0], [0.4, 0.5]]
    with pytest.raises(InputError, match="out of range"):
        GroundTruth("x", [[0, 0, 1, 1]], [0], [-1], [[0, 3, 0]])
    with pytest.raises(InputError, match="out of range"):
        Prediction("x", [[0, 0, 1, 1]], [0], [1.0], [[0, 1]], [[1, 0, 0, 0]])
    with pytest.raises(InputError, match="unknown class 'tree'"):
        V.class_index("tree")


def test_a_prediction_with_nothing_detected_is_an_empty_scene():
    """A black, white or 1-px image: no detection, colour scores of shape (0,) or (0, C) (issue #31)."""
    vocab = default_vocab()
    for colours in (np.zeros((0,)), np.zeros((0, len(vocab.colours))), []):
        pred = Prediction("blank", np.zeros((0, 4)), [], [], np.zeros((0, 2)), np.zeros((0, len(vocab.predicates))),
                          colours)
        assert pred.colour_scores is not None and pred.colour_scores.shape[0] == 0
        assert scene_json(pred, vocab) == {"scene_id": "blank", "objects": [], "relations": []}


def test_ignore_regions_of_a_scene_are_read_and_checked():
    raw = {"scene_id": "c", "objects": [], "relations": [],
           "ignore_regions": [{"class": "fruit", "bbox": [0, 0, 5, 5], "crowd": True}]}
    gt = ground_truth(scene_from_json(raw))
    assert gt.ignore_boxes.shape == (1, 4) and bool(gt.ignore_crowd[0]) and gt.num_objects == 0
    for bad in ([{"class": "fruit", "bbox": [0, 0, 5]}], [{"class": "tree", "bbox": [0, 0, 5, 5]}], "x",
                [{"class": "fruit", "bbox": [0, 0, "a", 5]}]):
        with pytest.raises(InputError):
            ground_truth(scene_from_json({**raw, "ignore_regions": bad}))
