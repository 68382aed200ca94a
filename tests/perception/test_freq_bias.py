"""The frequency bias counts by hand, and the frequency-only baseline."""

from __future__ import annotations

import numpy as np
import pytest

from perception.graph import GroundTruth, default_vocab
from perception.model.freq_bias import EPS, frequency_baseline, log_frequency, predicate_counts

V = default_vocab()
C, R = len(V.classes), len(V.predicates)
FRUIT, LEAF, STEM = (V.class_index(c) for c in ("fruit", "leaf", "stem"))
OCC, ATT = V.predicate_index("occluded"), V.predicate_index("attached_to")


def test_counts_foreground_and_overlapping_background():
    # fruit 0 overlaps leaf 1; stem 2 is far from both.
    gt = GroundTruth("a", [[0, 0, 10, 10], [5, 0, 15, 10], [50, 50, 60, 60]], [FRUIT, LEAF, STEM], [-1] * 3,
                     [[0, 1, OCC], [0, 2, ATT]])
    counts = predicate_counts([gt, gt], C, R)
    assert counts[FRUIT, LEAF, OCC + 1] == 2
    assert counts[FRUIT, STEM, ATT + 1] == 2
    assert counts[LEAF, FRUIT, 0] == 2  # unrelated but overlapping -> background
    assert counts[STEM, FRUIT, 0] == 0  # unrelated and not overlapping -> not counted
    assert counts.sum() == 6
    everywhere = predicate_counts([gt], C, R, must_overlap=False)
    assert everywhere[STEM, FRUIT, 0] == 1 and everywhere[STEM, LEAF, 0] == 1


def test_log_frequency_and_baseline_argmax():
    counts = np.zeros((C, C, R + 1))
    counts[FRUIT, LEAF] = [1, 3, 0, 0, 0]  # 1 background, 3 occluded
    bias = log_frequency(counts)
    assert bias[FRUIT, LEAF, OCC + 1] == pytest.approx(np.log(0.75 + EPS))
    assert bias[LEAF, LEAF, 0] == pytest.approx(np.log(EPS))  # never seen
    pred = frequency_baseline(bias, "x", [[0, 0, 1, 1], [2, 2, 3, 3]], [FRUIT, LEAF])
    assert pred.rel_pairs.tolist() == [[0, 1], [1, 0]]
    assert int(np.argmax(pred.rel_scores[0])) == OCC
    assert pred.rel_scores.shape == (2, R)
    assert pred.rel_scores[0, OCC] == pytest.approx((0.75 + EPS) / (1 + 5 * EPS))
