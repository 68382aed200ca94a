"""benchmarks/sgg_pixel_whatif.py: fruit pixels no detected fruit explains, visible boxes, bad input."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))

import pixel_classes as pc  # noqa: E402
import sgg_pixel_whatif as pw  # noqa: E402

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


def _split_by_stem() -> tuple[np.ndarray, np.ndarray]:
    """The scene of ``_scene(0.52)`` with a stem at 0.40 m across the hidden fruit's visible half,
    cutting it into two parts."""
    probs, depth = _scene(0.52)
    depth[:, 149:152] = 0.40
    probs[:, :, 149:152] = 0.0
    probs[2, :, 149:152] = 1.0  # stem
    return probs, depth


def test_the_parts_of_one_hidden_fruit_become_one_fruit() -> None:
    probs, depth = _split_by_stem()
    found = np.array([[32.0, 42.0, 69.0, 79.0]])
    parts = pw.fragments(probs, depth, found, FX, min_px=10)
    assert len(parts) == 2  # without grouping, the stem makes two fruits of one
    new, grown = pw.instances(probs, depth, found, FX)
    assert grown == {} and len(new) == 1
    box, score, colour = new[0]
    assert 142 <= box[0] <= 144 and 157 <= box[2] <= 159  # both parts (less the rim at the depth jump), one box
    assert score == pytest.approx(1.0) and pc.CLASSES[pc.FRUIT[colour]] == "green"
    # two fruits side by side are not one: no union wider than one fruit
    assert len(pw.instances(probs, depth, found, FX, diameter_m=0.005)[0]) == 2


def test_a_part_that_fits_a_detected_fruit_is_dropped_or_widens_its_box() -> None:
    probs, depth = _scene(0.52)
    short = np.array([[32.0, 42.0, 69.0, 62.0], [142.0, 42.0, 159.0, 79.0]])
    new, grown = pw.instances(probs, depth, short, FX)
    assert new == [] and grown == {}
    new, grown = pw.instances(probs, depth, short, FX, grow=True)
    assert new == [] and list(grown) == [0] and grown[0][3] >= 78  # the lower part joined detection 0


def test_a_leaf_behind_a_detected_leaf_in_its_box_is_a_new_leaf() -> None:
    depth = np.full((H, W), 1.5)
    probs = np.zeros((len(pc.CLASSES), H, W))
    probs[0] = 1.0
    for (x1, y1, x2, y2), z in (((20, 10, 120, 60), 0.45), ((60, 40, 180, 110), 0.55)):
        patch = depth[y1:y2, x1:x2]
        keep = patch > z
        patch[keep] = z
        probs[:, y1:y2, x1:x2][:, keep] = 0.0
        probs[pw.LEAF, y1:y2, x1:x2][keep] = 1.0
    front = np.array([[20.0, 10.0, 120.0, 60.0]])
    (box, score), = pw.leaves(probs, depth, front)
    assert np.allclose(box, [60.0, 40.0, 180.0, 110.0], atol=1.0) and score == pytest.approx(1.0)
    # the same leaf pixels within the front leaf's depth band: its own (a tilted leaf), nothing new
    level = np.where(np.isclose(depth, 0.55), 0.47, depth)
    assert pw.leaves(probs, level, np.array([[20.0, 10.0, 180.0, 110.0]])) == []
    assert pw.leaves(probs, depth, np.vstack([front, [[60.0, 40.0, 180.0, 110.0]]])) == []


def test_refine_occluded_cuts_only_the_fruits_a_detection_hides() -> None:
    _, depth = _scene(0.52)
    raw = {"boxes": np.array([[32.0, 42.0, 69.0, 79.0], [122.0, 42.0, 159.0, 79.0], [110.0, 20.0, 142.0, 100.0]]),
           "labels": np.array([0, 0, 1]), "scores": np.array([0.9, 0.9, 0.9])}
    assert pw.occluded_fruits(raw, depth, FX, 0.5) == {1}  # the fruit half behind the leaf, not the plain one
    raw["scores"] = np.array([0.9, 0.9, 0.1])  # the leaf below tau_det hides nothing
    assert pw.occluded_fruits(raw, depth, FX, 0.5) == set()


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
