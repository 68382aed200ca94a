"""perception/views/visible.py: the box of what the first camera sees of a fruit only the second view found."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from perception.relations.depth import DepthView
from perception.views.visible import MIN_VISIBLE_PX, first_view_box

_spec = importlib.util.spec_from_file_location(
    "relation_scenes", Path(__file__).parents[1] / "relations" / "scenes.py")
assert _spec is not None and _spec.loader is not None
scenes = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(scenes)

WHOLE_DISC = [45.0, 35.0, 75.0, 65.0]  # the fruit of scenes.leaf_and_fruit: r = 15 px at (60, 50), 0.5 m


def test_a_leaf_in_front_cuts_the_carried_box_down_to_the_fruits_visible_part() -> None:
    view, boxes, _ = scenes.leaf_and_fruit(leaf_in_front=True)  # the leaf covers the disc from v = 52 down
    got = first_view_box(WHOLE_DISC, 0.5, view)
    assert got == [float(v) for v in boxes[0]]  # the box of the fruit's own pixels, what a detector boxes
    assert got is not None and got[3] == 52.0 and got[3] < WHOLE_DISC[3]


def test_the_same_leaf_behind_the_fruit_leaves_the_whole_disc() -> None:
    view, boxes, _ = scenes.leaf_and_fruit(leaf_in_front=False)
    assert first_view_box(WHOLE_DISC, 0.5, view) == [float(v) for v in boxes[0]] == WHOLE_DISC


def test_a_fruit_the_first_view_does_not_see_at_all_keeps_no_box() -> None:
    depth = np.full((scenes.H, scenes.W), scenes.BACKGROUND_M)
    scenes.disc(depth, 60, 50, 15, 0.5)
    scenes.rect(depth, 40, 30, 80, 70, 0.4)  # a leaf over the whole fruit
    view = DepthView(depth, scenes.F, scenes.F, scenes.W / 2, scenes.H / 2)
    assert first_view_box(WHOLE_DISC, 0.5, view) is None
    scenes.disc(depth, 60, 50, 15, 0.3)  # ... and a nearer fruit in front of it: still not this one
    assert first_view_box(WHOLE_DISC, 0.5, view) is None


def test_a_few_pixels_are_not_a_box() -> None:
    depth = np.full((scenes.H, scenes.W), scenes.BACKGROUND_M)
    depth[50, 60:60 + MIN_VISIBLE_PX - 1] = 0.5
    view = DepthView(depth, scenes.F, scenes.F, scenes.W / 2, scenes.H / 2)
    assert first_view_box(WHOLE_DISC, 0.5, view) is None
    depth[50, 60:60 + MIN_VISIBLE_PX] = 0.5
    view = DepthView(depth, scenes.F, scenes.F, scenes.W / 2, scenes.H / 2)
    assert first_view_box(WHOLE_DISC, 0.5, view) == [60.0, 50.0, 60.0 + MIN_VISIBLE_PX, 51.0]


@pytest.mark.parametrize(("box", "depth_m"), [
    ([200.0, 200.0, 210.0, 210.0], 0.5),  # outside the image
    ([60.0, 50.0, 60.0, 50.0], 0.5),  # empty
    ([float("nan"), 35.0, 75.0, 65.0], 0.5),
    (WHOLE_DISC, float("nan")),
    (WHOLE_DISC, 0.0),
    ([45.0, 35.0, 75.0], 0.5),
])
def test_an_unusable_box_or_depth_gives_no_box(box: list[float], depth_m: float) -> None:
    view, _, _ = scenes.leaf_and_fruit(leaf_in_front=False)
    assert first_view_box(box, depth_m, view) is None
