"""Detection AP, object-class accuracy and attribute recall against hand-computed values."""

from __future__ import annotations

import numpy as np
import pytest

from perception.graph import GroundTruth, Prediction, default_vocab
from perception.objects_eval import (
    attribute_recall,
    attribute_tokens,
    average_precision,
    match_objects,
    object_accuracy,
)

V = default_vocab()
FRUIT, LEAF, STEM = (V.class_index(c) for c in ("fruit", "leaf", "stem"))
RED, GREEN, YELLOW = (V.colour_index(c) for c in ("red", "green", "yellow"))
NO_RELS = np.zeros((0, 2)), np.zeros((0, len(V.predicates)))


def pred(image_id, boxes, labels, scores, colours=None):
    return Prediction(image_id, boxes, labels, scores, *NO_RELS, colour_scores=colours)


def test_ap_101_point_by_hand():
    gt = GroundTruth("a", [[0, 0, 10, 10], [50, 50, 60, 60]], [FRUIT, FRUIT], [-1, -1], [])
    # TP (0.9), FP (0.8), TP (0.7): precision 1 up to recall 0.5, then 2/3.
    p = pred("a", [[0, 0, 10, 10], [100, 100, 110, 110], [50, 50, 60, 61]], [FRUIT] * 3, [0.9, 0.8, 0.7])
    ap = average_precision([gt], [p], len(V.classes))
    assert ap[FRUIT] == pytest.approx((51 * 1 + 50 * 2 / 3) / 101)
    assert np.isnan(ap[LEAF])  # no ground truth: left out of the mean


def test_ap_duplicate_detection_is_a_false_positive():
    gt = GroundTruth("a", [[0, 0, 10, 10]], [FRUIT], [-1], [])
    p = pred("a", [[0, 0, 10, 10], [0, 0, 10, 11]], [FRUIT, FRUIT], [0.9, 0.8])
    assert average_precision([gt], [p], len(V.classes))[FRUIT] == pytest.approx(1.0)
    p = pred("a", [[0, 0, 10, 11], [0, 0, 10, 10]], [FRUIT, FRUIT], [0.5, 0.8])
    assert average_precision([gt], [p], len(V.classes))[FRUIT] == pytest.approx(1.0)
    p = pred("a", [[0, 0, 10, 10]], [LEAF], [0.9])  # wrong class: a miss for fruit
    assert average_precision([gt], [p], len(V.classes))[FRUIT] == 0.0


def test_object_accuracy_counts_matched_objects():
    gt = GroundTruth("a", [[0, 0, 10, 10], [20, 0, 30, 10], [40, 0, 50, 10]], [FRUIT, LEAF, STEM],
                     [-1] * 3, [])
    p = pred("a", [[0, 0, 10, 10], [20, 0, 30, 10], [80, 80, 90, 90]], [FRUIT, STEM, STEM], [0.9, 0.8, 0.7])
    assert match_objects(gt, p) == {0: 0, 1: 1}
    acc = object_accuracy([gt], [p])
    assert acc.accuracy == pytest.approx(0.5)
    assert acc.recall == pytest.approx(2 / 3)


def test_attribute_recall_on_ripeness_and_rigidity():
    assert attribute_tokens() == ("ripe", "unripe", "rigid", "flexible")
    gt = GroundTruth("a", [[0, 0, 10, 10], [20, 0, 30, 10]], [FRUIT, LEAF], [RED, -1], [])
    colours = np.zeros((2, 3))
    colours[0, GREEN], colours[0, RED] = 0.7, 0.3  # unripe wins -> the GT "ripe" is missed
    p = pred("a", gt.boxes, gt.labels, [1.0, 1.0], colours)
    res = attribute_recall([gt], [p])
    assert res.recall[50] == pytest.approx(2 / 3)  # rigid + flexible, not ripe
    assert res.per_predicate[50] == {"ripe": 0.0, "unripe": None, "rigid": 1.0, "flexible": 1.0}
    assert res.mean_recall[50] == pytest.approx(2 / 3)
    colours[0] = [0.2, 0.3, 0.5]  # unripe = green + yellow = 0.8
    colours[0, RED] = 0.6
    colours[0, GREEN], colours[0, YELLOW] = 0.2, 0.2
    res = attribute_recall([gt], [pred("a", gt.boxes, gt.labels, [1.0, 1.0], colours)])
    assert res.recall[50] == pytest.approx(1.0)


def test_attribute_needs_the_right_class_and_the_top_k():
    gt = GroundTruth("a", [[0, 0, 10, 10]], [FRUIT], [RED], [])
    colours = np.array([[1.0, 0.0, 0.0]])
    res = attribute_recall([gt], [pred("a", gt.boxes, [STEM], [1.0], colours)])
    assert res.recall[50] == 0.0  # a stem is rigid too, but the class is wrong
    res = attribute_recall([gt], [pred("a", gt.boxes, [FRUIT], [1.0], colours)], ks=(1,))
    assert res.recall[1] == pytest.approx(0.5)  # ripe (1.0) and rigid (1.0) tie; K=1 keeps one


def test_a_detection_on_a_crowd_region_is_neither_hit_nor_false_positive():
    """pycocotools' ``iscrowd``: a crowd region is matched by intersection over the detection's area,
    after the plain boxes; it is never a miss."""
    crowd = GroundTruth("a", [[0, 0, 10, 10]], [FRUIT], [-1], [], ignore_boxes=[[100, 100, 200, 200]],
                        ignore_labels=[FRUIT], ignore_crowd=[True])
    # TP 0.9, then a detection inside the crowd region (IoU with it 0.01, overlap by area 1.0) at 0.95
    p = pred("a", [[0, 0, 10, 10], [110, 110, 120, 120]], [FRUIT, FRUIT], [0.9, 0.95])
    assert average_precision([crowd], [p], len(V.classes))[FRUIT] == pytest.approx(1.0)
    plain = GroundTruth("a", [[0, 0, 10, 10]], [FRUIT], [-1], [])
    assert average_precision([plain], [p], len(V.classes))[FRUIT] < 1.0  # without it: a false positive first
    # a leaf on a fruit's crowd region is still a leaf false positive; an ignore region (not crowd) needs IoU
    ignore = GroundTruth("a", [[0, 0, 10, 10]], [FRUIT], [-1], [], ignore_boxes=[[100, 100, 200, 200]],
                         ignore_labels=[FRUIT], ignore_crowd=[False])
    assert average_precision([ignore], [p], len(V.classes))[FRUIT] < 1.0
    p2 = pred("a", [[0, 0, 10, 10], [100, 100, 199, 200]], [FRUIT, FRUIT], [0.9, 0.95])
    assert average_precision([ignore], [p2], len(V.classes))[FRUIT] == pytest.approx(1.0)
    only_crowd = GroundTruth("b", [], [], [], [], ignore_boxes=[[0, 0, 5, 5]], ignore_labels=[FRUIT],
                             ignore_crowd=[True])
    assert np.isnan(average_precision([only_crowd], [pred("b", [], [], [])], len(V.classes))[FRUIT])
