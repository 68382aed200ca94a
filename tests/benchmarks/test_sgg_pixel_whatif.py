"""benchmarks/sgg_pixel_whatif.py: fruit pixels no detected fruit explains, visible boxes, bad input."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))

import pixel_classes as pc  # noqa: E402
import sgg_pixel_whatif as pw  # noqa: E402

from perception.relations.depth import DepthView  # noqa: E402

FX = 462.87
H, W = 120, 200


def _disc(cx: float, cy: float, r: float) -> np.ndarray:
    yy, xx = np.mgrid[0:H, 0:W]
    return np.asarray((xx - cx) ** 2 + (yy - cy) ** 2 <= r * r)


def _scene(hidden_depth_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Class probabilities and depth: a detected green fruit at 0.50 m (disc at x 50), a second
    green fruit (disc at x 140) at ``hidden_depth_m`` of which a leaf at 0.45 m hides the left half,
    on an empty background."""
    depth = np.zeros((H, W))
    cls = np.zeros((H, W), dtype=int)
    seen = _disc(50, 60, 18)
    depth[seen], cls[seen] = 0.50, 6
    other = _disc(140, 60, 18)
    depth[other], cls[other] = hidden_depth_m, 6
    leaf = np.zeros((H, W), dtype=bool)
    leaf[20:100, 110:142] = True
    depth[leaf], cls[leaf] = 0.45, 1
    probs = np.zeros((len(pc.CLASSES), H, W))
    probs[cls, np.arange(H)[:, None], np.arange(W)[None, :]] = 1.0
    return probs, depth


def test_a_half_hidden_fruit_no_detection_explains_becomes_a_fragment() -> None:
    probs, depth = _scene(0.52)
    found = np.array([[32.0, 42.0, 69.0, 79.0]])  # the detector boxed only the fruit in plain view
    new = pw.fragments(probs, depth, found, FX)
    assert len(new) == 1
    box, score, colour = new[0]
    assert box[0] >= 142 and box[2] <= 159 and score == pytest.approx(1.0)  # the visible right half
    assert pc.CLASSES[pc.FRUIT[colour]] == "green"
    # the same fruit once the detector has found it: nothing new
    both = np.vstack([found, [[142.0, 42.0, 159.0, 79.0]]])
    assert pw.fragments(probs, depth, both, FX) == []


def test_a_piece_of_a_detected_fruit_outside_its_box_is_not_a_new_fruit() -> None:
    probs, depth = _scene(0.52)
    # a box over the plain fruit's upper part only leaves its lower part out, at the fruit's depth
    short = np.array([[32.0, 42.0, 69.0, 62.0], [142.0, 42.0, 159.0, 79.0]])
    assert pw.fragments(probs, depth, short, FX) == []
    # without the rule (no part touches a detected fruit) that lower part would be a new fruit
    (box, _, _), = pw.fragments(probs, depth, short, FX, touch_px=-1e9)
    assert box[1] >= 62 and box[3] <= 79


def test_small_parts_are_not_fruits() -> None:
    probs, depth = _scene(0.52)
    found = np.array([[32.0, 42.0, 69.0, 79.0]])
    assert pw.fragments(probs, depth, found, FX, min_px=10_000) == []


def test_refine_occluded_cuts_only_the_fruits_a_detection_hides() -> None:
    _, depth = _scene(0.52)
    raw = {"boxes": np.array([[32.0, 42.0, 69.0, 79.0], [122.0, 42.0, 159.0, 79.0], [110.0, 20.0, 142.0, 100.0]]),
           "labels": np.array([0, 0, 1]), "scores": np.array([0.9, 0.9, 0.9])}
    view = DepthView(depth, FX, FX, (W - 1) / 2, (H - 1) / 2)
    assert pw.occluded_fruits(raw, view, 0.5) == {1}  # the fruit half behind the leaf, not the plain one
    raw["scores"] = np.array([0.9, 0.9, 0.1])  # the leaf below tau_det hides nothing
    assert pw.occluded_fruits(raw, view, 0.5) == set()


def test_the_visible_box_leaves_out_the_leaf_in_front() -> None:
    probs, depth = _scene(0.52)
    fruit = probs[list(pc.FRUIT)].sum(axis=0) > 0.5
    amodal = np.array([122.0, 42.0, 159.0, 79.0])  # the whole disc, half of it behind the leaf
    box = pw.visible_box(amodal, fruit, depth)
    assert box is not None and box[0] >= 142 and box[2] == pytest.approx(159.0)
    assert pw.visible_box(np.array([0.0, 0.0, 10.0, 10.0]), fruit, depth) is None  # no fruit pixels


def test_bad_arguments_are_one_line_and_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert pw.main(["render", str(tmp_path), "--seeds", "five"]) == 2
    assert pw.main(["train", str(tmp_path), str(tmp_path / "m.pt"), "--steps", "0"]) == 2
    assert pw.main(["fragments", str(tmp_path / "none"), str(tmp_path / "out"), str(tmp_path / "m.pt")]) == 2
    assert pw.main(["score", str(tmp_path), str(tmp_path / "m.pt")]) == 2  # no model file
    lines = [line for line in capsys.readouterr().err.splitlines() if line]
    assert len(lines) == 4 and all(line.startswith("sgg_pixel_whatif: ") for line in lines)
