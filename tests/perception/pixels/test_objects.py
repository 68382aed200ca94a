"""perception/pixels/objects.py: hidden fruits and leaves from pixel classes and depth."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from perception.graph import Prediction, default_vocab
from perception.pixels.net import CLASSES, FRUIT
from perception.pixels.objects import add_pixel_objects, hidden_fruits, hidden_leaves

_spec = importlib.util.spec_from_file_location("pixel_scenes", Path(__file__).with_name("scenes.py"))
assert _spec is not None and _spec.loader is not None
scenes = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(scenes)
FX = scenes.FX
PLAIN = [32.0, 42.0, 69.0, 79.0]  # the box of the fruit in plain view
VOCAB = default_vocab()


def test_a_half_hidden_fruit_no_detection_explains_is_a_new_fruit() -> None:
    probs, depth = scenes.fruit_behind_leaf()
    (box, score, colour), = hidden_fruits(probs, depth, np.array([PLAIN]), FX)[0]
    assert 142 <= box[0] <= 144 and 157 <= box[2] <= 159  # its visible right half
    assert score == pytest.approx(1.0) and CLASSES[FRUIT[colour]] == "green"
    # once the detector has found it: nothing new
    assert hidden_fruits(probs, depth, np.array([PLAIN, [142.0, 42.0, 159.0, 79.0]]), FX) == ([], {})


def test_the_parts_of_one_hidden_fruit_are_one_fruit() -> None:
    probs, depth = scenes.fruit_behind_leaf(stem=True)
    new, grown = hidden_fruits(probs, depth, np.array([PLAIN]), FX)
    assert grown == {} and len(new) == 1  # the stem cuts it in two parts: one fruit
    assert 142 <= new[0][0][0] <= 144 and 157 <= new[0][0][2] <= 159
    # a bound smaller than any fruit keeps the parts apart (and each is too small alone)
    assert len(hidden_fruits(probs, depth, np.array([PLAIN]), FX, diameter_m=0.005, min_px=10)[0]) == 2


def test_a_part_that_fits_a_detected_fruit_is_its_own() -> None:
    probs, depth = scenes.fruit_behind_leaf()
    short = np.array([[32.0, 42.0, 69.0, 62.0], [142.0, 42.0, 159.0, 79.0]])  # the plain fruit's upper part only
    assert hidden_fruits(probs, depth, short, FX) == ([], {})
    new, grown = hidden_fruits(probs, depth, short, FX, grow=True)
    assert new == [] and list(grown) == [0] and grown[0][3] >= 78  # its lower part widens its box


def test_small_parts_are_not_fruits() -> None:
    probs, depth = scenes.fruit_behind_leaf()
    assert hidden_fruits(probs, depth, np.array([PLAIN]), FX, min_px=10_000) == ([], {})


def test_a_leaf_behind_a_detected_leaf_is_a_new_leaf() -> None:
    probs, depth = scenes.leaf_behind_leaf()
    front = np.array([[20.0, 10.0, 120.0, 60.0]])
    (box, score), = hidden_leaves(probs, depth, front)
    assert np.allclose(box, [60.0, 40.0, 180.0, 110.0], atol=1.0) and score == pytest.approx(1.0)
    assert hidden_leaves(probs, depth, np.vstack([front, [[60.0, 40.0, 180.0, 110.0]]])) == []  # both found


def test_a_tilted_leaf_within_its_depth_band_is_one_leaf() -> None:
    probs, depth = scenes.leaf_behind_leaf(back_m=0.47)
    assert hidden_leaves(probs, depth, np.array([[20.0, 10.0, 180.0, 110.0]])) == []


def _pred(boxes: list[list[float]], classes: list[str], scores: list[float]) -> Prediction:
    n = len(boxes)
    pairs = [[i, j] for i in range(n) for j in range(n) if i != j]
    return Prediction("hand", np.array(boxes), [VOCAB.class_index(c) for c in classes], scores, pairs,
                      np.full((len(pairs), len(VOCAB.predicates)), 0.1), np.zeros((n, len(VOCAB.colours))))


def test_added_objects_are_appended_and_the_model_s_detections_keep_their_indices() -> None:
    probs, depth = scenes.fruit_behind_leaf()
    pred = _pred([PLAIN, [110.0, 20.0, 142.0, 100.0]], ["fruit", "leaf"], [0.9, 0.8])
    out, added = add_pixel_objects(pred, probs, depth, FX, tau_det=0.5)
    assert added.to_json() == {"fruits": 1, "leaves": 0}
    assert np.array_equal(out.boxes[:2], pred.boxes) and np.array_equal(out.rel_pairs, pred.rel_pairs)
    assert VOCAB.classes[int(out.labels[2])] == "fruit" and out.scores[2] == pytest.approx(1.0)
    assert out.colour_scores is not None and VOCAB.colours[int(np.argmax(out.colour_scores[2]))] == "green"


def test_a_detection_below_tau_det_counts_as_not_found() -> None:
    probs, depth = scenes.fruit_behind_leaf()
    leaf = [110.0, 20.0, 142.0, 100.0]
    pred = _pred([PLAIN, [142.0, 42.0, 159.0, 79.0], leaf], ["fruit", "fruit", "leaf"], [0.9, 0.2, 0.9])
    assert add_pixel_objects(pred, probs, depth, FX, tau_det=0.5)[1].to_json() == {"fruits": 1, "leaves": 0}
    same, added = add_pixel_objects(pred, probs, depth, FX, tau_det=0.1)
    assert added.to_json() == {"fruits": 0, "leaves": 0} and same is pred
