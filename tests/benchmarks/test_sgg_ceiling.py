"""benchmarks/sgg_ceiling.py: the oracle graphs of the decision ladder, on a hand-made frame."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))

import sgg_ceiling as sc  # noqa: E402

from perception.graph import GroundTruth, Prediction  # noqa: E402

FRUIT, LEAF = 0, 1


def _truth() -> GroundTruth:
    """A visible fruit (0), a half-hidden fruit (1) behind a leaf (2); 1 occluded by 2."""
    boxes = np.array([[10, 10, 30, 30], [40, 10, 50, 30], [35, 0, 60, 40]], dtype=np.float64)
    return GroundTruth(image_id="s", boxes=boxes, labels=np.array([FRUIT, FRUIT, LEAF]),
                       colours=np.array([0, 1, -1]), relations=np.array([[1, 2, 0]]),
                       object_ids=(5, 6, 7))


def _model() -> Prediction:
    """The model saw fruit 0 with a loose box, the leaf, and a false fruit; it missed fruit 1,
    called fruit 0 green, and scored one more detection below the gate."""
    boxes = np.array([[8, 8, 32, 34], [35, 0, 60, 40], [70, 70, 80, 80], [0, 0, 5, 5]], dtype=np.float64)
    colours = np.array([[0.1, 0.9, 0.0], [0.0, 1.0, 0.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])
    return Prediction("s", boxes, np.array([FRUIT, LEAF, FRUIT, FRUIT]), np.array([0.9, 0.8, 0.7, 0.2]),
                      np.zeros((0, 2), dtype=np.int64), np.zeros((0, 4)), colours)


def test_match_is_one_to_one_by_class_and_iou() -> None:
    m = sc.match(np.array(_model().boxes[:3]), np.array(_model().labels[:3]), _truth())
    assert m == {0: 0, 1: 2}  # the false fruit matches nothing
    # a leaf detection on the fruit's box is another class: no match
    assert sc.match(np.array([[10, 10, 30, 30]], dtype=np.float64), np.array([LEAF]), _truth()) == {}
    # two detections of one object: only the better one is matched
    two = np.array([[10, 10, 30, 30], [12, 12, 30, 30]], dtype=np.float64)
    assert sc.match(two, np.array([FRUIT, FRUIT]), _truth()) == {0: 0}


def test_model_rung_keeps_the_model_above_the_gate() -> None:
    p = sc.with_truth_parts(_model(), _truth(), frozenset(), 0.5, 3)
    assert len(p.labels) == 3 and np.allclose(p.boxes[0], [8, 8, 32, 34])
    assert len(p.rel_pairs) == 6 and not p.rel_scores.any()


def test_each_part_comes_from_the_truth() -> None:
    gt = _truth()
    boxes = sc.with_truth_parts(_model(), gt, frozenset({"boxes"}), 0.5, 3)
    assert np.allclose(boxes.boxes[0], gt.boxes[0]) and np.allclose(boxes.boxes[2], [70, 70, 80, 80])
    colours = sc.with_truth_parts(_model(), gt, frozenset({"colours"}), 0.5, 3)
    assert colours.colour_scores is not None and colours.colour_scores[0].argmax() == 0  # red, as the truth says
    missed = sc.with_truth_parts(_model(), gt, frozenset({"missed"}), 0.5, 3)
    assert len(missed.labels) == 4 and np.allclose(missed.boxes[3], gt.boxes[1]) and missed.scores[3] == 1.0
    false = sc.with_truth_parts(_model(), gt, frozenset({"false"}), 0.5, 3)
    assert sorted(false.labels.tolist()) == [FRUIT, LEAF]
    everything = sc.with_truth_parts(_model(), gt, sc.RUNGS["model+all four"], 0.5, 3)
    assert sorted(map(tuple, everything.boxes.tolist())) == sorted(map(tuple, gt.boxes.tolist()))


def test_truth_rungs() -> None:
    gt = _truth()
    full = sc.truth_prediction(_model(), gt, True, 4, 3)
    assert np.allclose(full.boxes, gt.boxes) and (full.scores == 1).all()
    k = [tuple(p) for p in full.rel_pairs.tolist()].index((1, 2))
    assert full.rel_scores[k, 0] == 1.0 and full.rel_scores.sum() == 1.0
    bare = sc.truth_prediction(_model(), gt, False, 4, 3)
    assert not bare.rel_scores.any() and len(bare.rel_pairs) == 6


def test_classes_limit_the_parts_to_one_class() -> None:
    gt, every = _truth(), sc.RUNGS["model+all four"]
    leaves = sc.with_truth_parts(_model(), gt, every, 0.5, 3, frozenset({LEAF}))
    # the fruits stay the model's: the loose box, the false fruit, fruit 1 still missed
    assert sorted(map(tuple, leaves.boxes.tolist())) == sorted([(8, 8, 32, 34), (35, 0, 60, 40), (70, 70, 80, 80)])
    fruits = sc.with_truth_parts(_model(), gt, every, 0.5, 3, frozenset({FRUIT}))
    assert sorted(map(tuple, fruits.boxes.tolist())) == sorted(map(tuple, gt.boxes.tolist()))
    assert sorted(fruits.labels.tolist()) == [FRUIT, FRUIT, LEAF]


def test_an_unknown_class_is_one_line_before_any_frame_is_read(tmp_path: Path,
                                                               capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as stop:
        sc.main([str(tmp_path / "absent"), str(tmp_path / "absent"), "--classes", "leaf,bogus"])
    assert stop.value.code == 2
    assert "--classes: unknown class bogus" in capsys.readouterr().err
