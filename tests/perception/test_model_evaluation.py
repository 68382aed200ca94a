"""perception.model.evaluation: the ground-truth ceiling at the same K."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("torch")

from perception.evaluate import EvalConfig, evaluate  # noqa: E402
from perception.graph import GroundTruth  # noqa: E402
from perception.model.evaluation import ground_truth_as_prediction  # noqa: E402


def _gt(n_pairs_with_two: int) -> GroundTruth:
    boxes = np.array([[10.0 * i, 0.0, 10.0 * i + 8, 8.0] for i in range(4)])
    rel = [[0, 1, 0], [1, 2, 2], [2, 3, 3]]  # three pairs, one predicate each
    rel += [[0, 1, 1]] * n_pairs_with_two  # the first pair also carries a second predicate
    return GroundTruth("g", boxes, np.array([0, 3, 2, 1]), np.array([0, -1, -1, -1]), np.array(rel))


def test_the_ground_truth_against_itself_is_the_ceiling() -> None:
    cfg = EvalConfig(ks=(1, 50))
    one = _gt(0)
    perfect = evaluate([one], [ground_truth_as_prediction(one, 4, 3)], "sgdet", cfg)
    assert perfect.relations.recall[50] == 1.0 and perfect.detection_map50 == pytest.approx(1.0)
    assert perfect.relations.recall[1] == pytest.approx(1 / 3)  # K below the relation count caps R@K
    two = _gt(1)
    capped = evaluate([two], [ground_truth_as_prediction(two, 4, 3)], "sgdet", cfg)
    assert capped.relations.recall[50] == pytest.approx(3 / 4)  # one predicate per pair with the constraint
    assert capped.relations_nogc.recall[50] == 1.0
