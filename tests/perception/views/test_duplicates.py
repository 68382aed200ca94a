"""perception/views/duplicates.py: one fruit seen twice, the first view's detection at its occluder's depth."""

from __future__ import annotations

from typing import Any

from perception.views.duplicates import LEAF_DEPTH_M, NEARER_M, seen_twice


def _fruit(i: int, box: list[float], depth: float) -> dict[str, Any]:
    return {"id": i, "class": "fruit", "bbox": box, "depth": depth}


LEAF = {"id": 4, "class": "leaf", "bbox": [40.0, 20.0, 90.0, 60.0], "depth": 0.45}


def test_a_fruit_boxed_at_its_leafs_depth_and_added_again_by_the_second_view_is_one_fruit() -> None:
    first = _fruit(1, [50.0, 40.0, 80.0, 70.0], 0.455)  # the leaf's depth: box and leaf measured together
    added = _fruit(9, [56.0, 40.0, 80.0, 68.0], 0.51)  # the second camera measured the fruit itself
    assert seen_twice([first, LEAF, added], [9]) == [(1, 9)]


def test_a_fruit_really_in_front_of_a_hidden_one_is_kept() -> None:
    front = _fruit(1, [50.0, 40.0, 80.0, 70.0], 0.40)  # its own depth: no leaf lies at it
    behind = _fruit(9, [56.0, 40.0, 80.0, 68.0], 0.46)
    assert seen_twice([front, LEAF, behind], [9]) == []
    assert seen_twice([front, behind], [9]) == []  # no leaf at all


def test_only_the_same_place_and_a_nearer_first_view_depth_make_one_fruit() -> None:
    first = _fruit(1, [50.0, 40.0, 80.0, 70.0], 0.455)
    elsewhere = _fruit(9, [80.0, 40.0, 110.0, 70.0], 0.51)  # beside it in the image
    assert seen_twice([first, LEAF, elsewhere], [9]) == []
    level = _fruit(9, [56.0, 40.0, 80.0, 68.0], 0.455 + NEARER_M - 0.005)  # about as deep: not one fruit
    assert seen_twice([first, LEAF, level], [9]) == []
    far_leaf = {**LEAF, "depth": 0.455 - LEAF_DEPTH_M - 0.01}
    assert seen_twice([first, far_leaf, _fruit(9, [56.0, 40.0, 80.0, 68.0], 0.51)], [9]) == []


def test_each_first_view_fruit_is_replaced_at_most_once_by_the_best_overlap() -> None:
    first = _fruit(1, [50.0, 40.0, 80.0, 70.0], 0.455)
    good = _fruit(8, [51.0, 40.0, 80.0, 70.0], 0.51)
    fair = _fruit(9, [58.0, 44.0, 80.0, 70.0], 0.51)
    assert seen_twice([first, LEAF, good, fair], [8, 9]) == [(1, 8)]


def test_objects_without_a_usable_box_or_depth_take_no_part() -> None:
    first = _fruit(1, [50.0, 40.0, 80.0, 70.0], 0.455)
    added = _fruit(9, [56.0, 40.0, 80.0, 68.0], 0.51)
    assert seen_twice([{**first, "depth": None}, LEAF, added], [9]) == []
    assert seen_twice([first, LEAF, {**added, "bbox": [1.0, 2.0]}], [9]) == []
    assert seen_twice([first, LEAF, added], []) == []
