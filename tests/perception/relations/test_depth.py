"""perception/relations/depth.py: per-object depth, and a fruit's depth behind the occluder filling its box."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from perception.relations.depth import CORNERS_SHARE, depth_behind_m, object_depth_m

_spec = importlib.util.spec_from_file_location("relation_scenes", Path(__file__).with_name("scenes.py"))
assert _spec is not None and _spec.loader is not None
scenes = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(scenes)
BAND_M, BEHIND_MAX_M = 0.04, 0.15


def mostly_hidden() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A fruit (r = 15 px at 0.5 m) whose lower right a leaf 5 cm in front hides: only an L-shaped
    rim is seen, and the leaf fills most of the rim's box. Returns depth, fruit box, leaf box."""
    depth = np.full((scenes.H, scenes.W), scenes.BACKGROUND_M)
    scenes.disc(depth, 60, 50, 15, 0.5)
    scenes.rect(depth, 52, 42, 100, 90, 0.45)
    return depth, np.array(scenes.visible_box(depth, 0.5)), np.array(scenes.visible_box(depth, 0.45))


def test_a_fruit_whose_box_a_leaf_fills_is_found_behind_it() -> None:
    depth, fruit, leaf = mostly_hidden()
    z_m = object_depth_m(depth, fruit, "fruit")
    assert z_m == pytest.approx(0.45)  # the box median is the leaf's: the fruit would seem in front
    z_leaf = object_depth_m(depth, leaf, "leaf")
    assert depth_behind_m(depth, fruit, z_m, [(leaf, z_leaf)], BAND_M, BEHIND_MAX_M) == pytest.approx(0.5)


def test_a_fruit_in_plain_view_keeps_its_depth_when_a_leaf_just_behind_takes_its_pixels() -> None:
    depth = np.full((scenes.H, scenes.W), 0.6)  # an unseen organ 10 cm behind: all the box's corners show
    scenes.disc(depth, 60, 50, 15, 0.5)
    fruit = np.array(scenes.visible_box(depth, 0.5))
    z_m = object_depth_m(depth, fruit, "fruit")
    assert z_m == pytest.approx(0.5)
    leaf = np.array([20.0, 10.0, 110.0, 95.0])  # a leaf 2 cm behind whose box holds the fruit's
    patch = depth[int(fruit[1]):int(fruit[3]), int(fruit[0]):int(fruit[2])]
    assert (patch > 0.55).mean() < CORNERS_SHARE  # only the corners are left behind it
    assert depth_behind_m(depth, fruit, z_m, [(leaf, 0.52)], BAND_M, BEHIND_MAX_M) == pytest.approx(0.5)


def test_no_detection_at_the_median_or_only_background_behind_leaves_the_depth() -> None:
    depth, fruit, leaf = mostly_hidden()
    z_m = object_depth_m(depth, fruit, "fruit")
    assert depth_behind_m(depth, fruit, z_m, [(leaf, 0.3)], BAND_M, BEHIND_MAX_M) == z_m  # no one at the median
    assert depth_behind_m(depth, fruit, z_m, [], BAND_M, BEHIND_MAX_M) == z_m
    # with the fruit 0.3 m behind the leaf (beyond BEHIND_MAX_M), what is left counts as background
    far = np.where(np.isclose(depth, 0.5), 0.75, depth)
    assert depth_behind_m(far, fruit, z_m, [(leaf, 0.45)], BAND_M, BEHIND_MAX_M) == z_m
