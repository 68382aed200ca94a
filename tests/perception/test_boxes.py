"""Box arithmetic by hand."""

from __future__ import annotations

import numpy as np
import pytest

from perception.boxes import clip_boxes, iou_matrix, union_box


def test_iou_by_hand_both_conventions():
    a = np.array([[0, 0, 10, 10]])
    b = np.array([[5, 0, 15, 10], [20, 20, 30, 30], [0, 0, 10, 10]])
    assert iou_matrix(a, b)[0] == pytest.approx([50 / 150, 0.0, 1.0])
    assert iou_matrix(a, b, plus_one=True)[0, 0] == pytest.approx(66 / (121 + 121 - 66))
    assert iou_matrix(np.zeros((0, 4)), b).shape == (0, 3)


def test_union_and_clip():
    assert union_box([[0, 5, 10, 10]], [[5, 0, 20, 8]]).tolist() == [[0, 0, 20, 10]]
    out = clip_boxes(np.array([[-5, -5, 3, 50], [10, 10, 10.2, 12]]), 20, 20)
    assert out.tolist() == [[0, 0, 3, 20], [10, 10, 11, 12]]
