"""Triplet recall against hand-computed values (graph constraint on/off, absent predicates)."""

from __future__ import annotations

import numpy as np
import pytest

from perception.graph import GroundTruth, Prediction, default_vocab
from perception.recall import RecallAccumulator, match_triplets, ranked_triplets

V = default_vocab()
OCC, ATT, NEAR, FRONT = (V.predicate_index(p) for p in ("occluded", "attached_to", "near", "in_front_of"))
FRUIT, LEAF, STEM = (V.class_index(c) for c in ("fruit", "leaf", "stem"))
BOXES1 = [[0, 0, 10, 10], [20, 0, 30, 10], [40, 0, 50, 10]]


def rel_rows(rows: dict[tuple[int, int], dict[int, float]]) -> tuple[np.ndarray, np.ndarray]:
    pairs = np.array(list(rows), dtype=np.int64).reshape(-1, 2)
    scores = np.zeros((len(rows), len(V.predicates)))
    for k, dist in enumerate(rows.values()):
        for p, s in dist.items():
            scores[k, p] = s
    return pairs, scores


def image1() -> tuple[GroundTruth, Prediction]:
    """Three objects; the pair (0, 1) carries two GT predicates (occluded and near)."""
    gt = GroundTruth("img1", BOXES1, [FRUIT, LEAF, STEM], [0, -1, -1],
                     [[0, 1, OCC], [0, 1, NEAR], [1, 2, ATT]])
    pairs, scores = rel_rows({(0, 1): {OCC: 0.6, NEAR: 0.3}, (1, 2): {ATT: 0.2, NEAR: 0.5},
                              (2, 0): {NEAR: 0.9}})
    return gt, Prediction("img1", BOXES1, [FRUIT, LEAF, STEM], [1, 1, 1], pairs, scores)


def image2(shift: float = 6.0) -> tuple[GroundTruth, Prediction]:
    """Two overlapping fruits, <1 near 0>; the predicted box of object 1 is shifted."""
    gt = GroundTruth("img2", [[0, 0, 10, 10], [5, 0, 15, 10]], [FRUIT, FRUIT], [0, 1], [[1, 0, NEAR]])
    pairs, scores = rel_rows({(1, 0): {NEAR: 0.5}})
    pred = Prediction("img2", [[0, 0, 10, 10], [shift, 0, shift + 10, 10]], [FRUIT, FRUIT],
                      [0.8, 0.5], pairs, scores)
    return gt, pred


def image3() -> tuple[GroundTruth, Prediction]:
    """No GT relation: skipped by recall, whatever is predicted."""
    gt = GroundTruth("img3", [[0, 0, 5, 5], [10, 10, 20, 20]], [LEAF, LEAF], [-1, -1], [])
    pairs, scores = rel_rows({(0, 1): {NEAR: 0.9}})
    return gt, Prediction("img3", gt.boxes, gt.labels, [1, 1], pairs, scores)


def accumulate(images, gc: bool, ks=(1, 2, 5), absent_as_zero: bool = False):
    acc = RecallAccumulator(V.predicates, ks, gc, absent_as_zero=absent_as_zero)
    per_image = [acc.add(gt, pred) for gt, pred in images]
    return per_image, acc.result()


def test_ranking_graph_constraint_keeps_one_predicate_per_pair():
    _, pred = image1()
    trip, score = ranked_triplets(pred, graph_constraint=True)
    assert trip.tolist() == [[2, 0, NEAR], [0, 1, OCC], [1, 2, NEAR]]
    assert score.tolist() == pytest.approx([0.9, 0.6, 0.5])
    trip, score = ranked_triplets(pred, graph_constraint=False, top=5)
    assert trip.tolist() == [[2, 0, NEAR], [0, 1, OCC], [1, 2, NEAR], [0, 1, NEAR], [1, 2, ATT]]


def test_object_scores_enter_the_triplet_score():
    """Eq. (15): s_i * s_j * P(r); a confident predicate between weak objects ranks lower."""
    boxes = [[0, 0, 10, 10], [20, 0, 30, 10], [40, 0, 50, 10], [60, 0, 70, 10]]
    pairs, scores = rel_rows({(0, 1): {OCC: 0.9}, (2, 3): {OCC: 0.2}})
    pred = Prediction("x", boxes, [FRUIT] * 4, [0.1, 0.1, 1.0, 1.0], pairs, scores)
    trip, score = ranked_triplets(pred)
    assert trip[:, :2].tolist() == [[2, 3], [0, 1]]
    assert score.tolist() == pytest.approx([0.2, 0.009])


def test_recall_with_and_without_graph_constraint_by_hand():
    per, res = accumulate([image1()], gc=True)
    assert per[0] == pytest.approx({1: 0.0, 2: 1 / 3, 5: 1 / 3})
    per, res_ng = accumulate([image1()], gc=False)
    # Unconstrained, the 4th and 5th candidates add <0 near 1> and <1 attached_to 2>.
    assert per[0] == pytest.approx({1: 0.0, 2: 1 / 3, 5: 1.0})
    assert not res_ng.graph_constraint


def test_split_recall_mean_recall_and_an_absent_predicate():
    images = [image1(), image2(), image3()]
    per, res = accumulate(images, gc=True)
    assert per[2] is None  # no GT relation: not averaged
    assert res.num_images == 2
    assert res.recall[5] == pytest.approx((1 / 3 + 1) / 2)
    # occluded 1/1 (img1); attached_to 0/1 (img1); near 0/1 (img1) and 1/1 (img2) -> 0.5.
    assert res.per_predicate[5] == pytest.approx({"occluded": 1.0, "attached_to": 0.0, "near": 0.5,
                                                  "in_front_of": None})
    assert res.absent == ("in_front_of",)
    assert res.mean_recall[5] == pytest.approx((1 + 0 + 0.5) / 3)
    _, res0 = accumulate(images, gc=True, absent_as_zero=True)
    assert res0.mean_recall[5] == pytest.approx((1 + 0 + 0.5) / 4)  # SGG-Benchmark's convention
    _, ng = accumulate(images, gc=False)
    assert ng.recall[5] == pytest.approx(1.0)
    assert ng.mean_recall[5] == pytest.approx(1.0)


def test_box_iou_threshold_is_applied_to_both_ends():
    gt, pred = image2(shift=6.0)  # IoU 90/110 = 0.82
    assert [m.tolist() for m in match_triplets(gt, pred, np.array([[1, 0, NEAR]]))] == [[0]]
    gt, pred = image2(shift=9.0)  # IoU 60/140 = 0.43 < 0.5
    assert [m.tolist() for m in match_triplets(gt, pred, np.array([[1, 0, NEAR]]))] == [[]]
    per, _ = accumulate([image2(shift=9.0)], gc=True)
    assert per[0] == {1: 0.0, 2: 0.0, 5: 0.0}


def test_labels_must_agree():
    gt, pred = image1()
    wrong = Prediction("img1", pred.boxes, [LEAF, LEAF, STEM], pred.scores, pred.rel_pairs, pred.rel_scores)
    per, _ = accumulate([(gt, wrong)], gc=True)
    assert per[0][5] == 0.0  # <fruit occluded leaf> predicted as <leaf occluded leaf>


def test_repeated_pairs_are_merged_and_self_pairs_ignored():
    gt, pred = image1()
    pairs = np.array([[0, 1], [0, 1], [1, 1]])
    scores = np.zeros((3, len(V.predicates)))
    scores[0, NEAR], scores[1, OCC], scores[2, OCC] = 0.4, 0.7, 1.0
    p2 = Prediction("img1", pred.boxes, pred.labels, pred.scores, pairs, scores)
    trip, score = ranked_triplets(p2)
    assert trip.tolist() == [[0, 1, OCC]]
    assert score.tolist() == pytest.approx([0.7])
