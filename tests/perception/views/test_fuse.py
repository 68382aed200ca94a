"""Two views fused by 3-D position (perception/views/fuse.py), on hand-made scene graphs: the
second camera stands 0.1 m to the right of the first (B = the first camera's optical frame)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from perception.views.fuse import align_view, fuse_views, match_objects, moved_object, with_unseen

F, CX, CY = 300.0, 159.5, 89.5


def _camera(x_m: float) -> dict[str, Any]:
    t = np.eye(4)
    t[0, 3] = x_m
    return {"width": 320, "height": 180, "fx": F, "fy": F, "cx": CX, "cy": CY, "T_base_camera": t.tolist()}


def _obj(oid: int, cls: str, p_b: tuple[float, float, float], cam_x_m: float, score: float,
         half_px: float = 12.0) -> dict[str, Any]:
    """An object centred at ``p_b`` (B) as the camera at ``cam_x_m`` sees it: centre and box."""
    c = [p_b[0] - cam_x_m, p_b[1], p_b[2]]
    u, v = F * c[0] / c[2] + CX, F * c[1] / c[2] + CY
    return {"id": oid, "class": cls, "bbox": [u - half_px, v - half_px, u + half_px, v + half_px],
            "score": score, "center_3d": c, "depth": c[2]}


LEAF_B, STEM_B, FRUIT_B = (0.0, 0.0, 0.40), (-0.05, 0.0, 0.55), (0.03, 0.0, 0.50)


def _first() -> dict[str, Any]:
    """The first view: the fruit is hidden behind the leaf (not detected)."""
    return {"scene_id": "v1", "camera": _camera(0.0),
            "objects": [_obj(0, "leaf", LEAF_B, 0.0, 0.6, 30), _obj(1, "stem", STEM_B, 0.0, 0.9)],
            "relations": [{"subject": 0, "predicate": "attached_to", "object": 1, "score": 0.7}]}


def _second(fruit_b: tuple[float, float, float] = FRUIT_B) -> dict[str, Any]:
    """The second view (0.1 m right): it sees the fruit beside the leaf (ids of its own: the fruit is 0)."""
    return {"scene_id": "v2", "camera": _camera(0.1),
            "objects": [_obj(0, "fruit", fruit_b, 0.1, 0.8), _obj(1, "leaf", (0.005, 0.0, 0.41), 0.1, 0.9, 30),
                        _obj(2, "stem", STEM_B, 0.1, 0.5)],
            "relations": [{"subject": 0, "predicate": "occluded", "object": 1, "score": 0.8},
                          {"subject": 1, "predicate": "attached_to", "object": 2, "score": 0.4}]}


def test_a_fruit_hidden_in_the_first_view_is_recovered_from_the_second() -> None:
    first = _first()
    fusion = fuse_views(first, _second())
    fused = fusion.scene
    fruits = [o for o in fused["objects"] if o["class"] == "fruit"]
    assert len(fruits) == 1
    fruit = fruits[0]
    assert fruit["id"] == 2  # a new id above the first view's (the second view called it 0, the leaf's id here)
    assert np.allclose(fruit["center_3d"], FRUIT_B, atol=1e-6)  # in the first camera's frame
    u = 0.5 * (fruit["bbox"][0] + fruit["bbox"][2])
    assert u == pytest.approx(F * FRUIT_B[0] / FRUIT_B[2] + CX, abs=0.1)  # its box in the first image
    # the second view's evidence, renamed: the fruit is occluded by the first view's leaf 0
    assert {"subject": 2, "predicate": "occluded", "object": 0, "score": 0.8} in fused["relations"]
    assert [(s, f) for s, f, _ in fusion.matched] == [(1, 0), (2, 1)] and fusion.added == ((0, 2),)
    assert first["objects"][0]["score"] == 0.6 and len(first["objects"]) == 2  # the input is unchanged


def test_scores_keep_the_larger_and_first_view_evidence_is_never_lost() -> None:
    fused = fuse_views(_first(), _second()).scene
    by_id = {o["id"]: o for o in fused["objects"]}
    assert by_id[0]["score"] == 0.9 and by_id[1]["score"] == 0.9  # leaf: the second's 0.9; stem: the first's
    attached = [r for r in fused["relations"] if r["predicate"] == "attached_to"]
    assert attached == [{"subject": 0, "predicate": "attached_to", "object": 1, "score": 0.7}]  # max(0.7, 0.4)


def test_objects_farther_apart_than_their_class_allows_are_not_matched() -> None:
    far = (0.03, 0.0, 0.50 + 0.06)  # 6 cm deeper than any fruit of the first view could be
    first = {**_first(), "objects": [*_first()["objects"], _obj(5, "fruit", FRUIT_B, 0.0, 0.3)]}
    assert 0 not in match_objects(first, _second(far))
    assert match_objects(first, _second())[0][0] == 5  # at the same place: the same fruit
    fused = fuse_views(first, _second()).scene
    assert sum(o["class"] == "fruit" for o in fused["objects"]) == 1
    assert next(o for o in fused["objects"] if o["id"] == 5)["score"] == 0.8


def test_an_object_outside_the_first_image_is_dropped() -> None:
    second = _second()
    second["objects"].append(_obj(9, "fruit", (0.5, 0.0, 0.5), 0.1, 0.9))  # beyond the first image's right edge
    fusion = fuse_views(_first(), second)
    assert fusion.dropped == (9,) and all(o["class"] != "fruit" or o["id"] == 2 for o in fusion.scene["objects"])
    assert moved_object(second["objects"][-1], second["camera"], _first()["camera"]) is None


def test_align_keeps_the_second_views_geometry_and_relations_under_the_first_views_ids() -> None:
    aligned, matches = align_view(_first(), _second())
    ids = sorted(o["id"] for o in aligned["objects"])
    assert ids == [0, 1, 2] and matches[1][0] == 0
    leaf = next(o for o in aligned["objects"] if o["id"] == 0)
    assert leaf["center_3d"] == _second()["objects"][1]["center_3d"]  # what the second view saw
    assert {"subject": 2, "predicate": "occluded", "object": 0, "score": 0.8} in aligned["relations"]
    assert len(aligned["relations"]) == 2  # only the second view's


def test_with_unseen_carries_the_earlier_objects_the_view_missed() -> None:
    second = _second()
    second["objects"] = [o for o in second["objects"] if o["class"] != "stem"]
    second["relations"] = second["relations"][:1]
    aligned, _ = align_view(_first(), second)
    full = with_unseen(aligned, _first())
    stem = next(o for o in full["objects"] if o["id"] == 1)
    assert np.allclose(stem["center_3d"], [STEM_B[0] - 0.1, 0.0, STEM_B[2]])  # in the view's camera
    assert full["relations"] == aligned["relations"]


def test_added_keeps_only_the_second_views_relations_of_the_objects_it_added() -> None:
    """``second_relations="added"``: the added fruit comes with its ``occluded``; the second view's
    ``attached_to`` between two objects both views saw does not raise the first view's score."""
    fused = fuse_views(_first(), _second(), second_relations="added").scene
    assert {"subject": 2, "predicate": "occluded", "object": 0, "score": 0.8} in fused["relations"]
    assert fused["relations"][:len(_first()["relations"])] == _first()["relations"]  # the first view's, as they were
    second = _second()
    second["relations"].append({"subject": 1, "predicate": "near", "object": 2, "score": 0.9})  # leaf near stem
    fused = fuse_views(_first(), second, second_relations="added").scene
    assert not any(r["predicate"] == "near" for r in fused["relations"])  # both ends matched: not taken
    assert any(r["predicate"] == "near" for r in fuse_views(_first(), second).scene["relations"])  # "all" takes it
    with pytest.raises(ValueError, match="second_relations"):
        fuse_views(_first(), _second(), second_relations="some")


def test_add_classes_adds_only_those_classes_and_drops_the_rest() -> None:
    second = _second()
    second["objects"].append(_obj(7, "leaf", (0.02, 0.0, 0.30), 0.1, 0.9, 30))  # a leaf only the second view saw
    second["relations"].append({"subject": 0, "predicate": "occluded", "object": 7, "score": 0.9})
    fusion = fuse_views(_first(), second, second_relations="added", add_classes={"fruit"})
    assert 7 in fusion.dropped and [s for s, _ in fusion.added] == [0]  # the fruit, not the leaf
    ids = {o["id"] for o in fusion.scene["objects"]}
    assert all(r["subject"] in ids and r["object"] in ids for r in fusion.scene["relations"])  # not the leaf
    assert len(fuse_views(_first(), second).added) == 2  # every class by default
