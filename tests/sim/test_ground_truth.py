"""Ground-truth relations on hand-built tiny scenes."""

from __future__ import annotations

from hand_canopy import hand_scene  # registered by tests/conftest.py

from agrilogic.sim.bundle import scene_from_canopy


def _triples(graph: dict) -> set[tuple[str, str, str]]:
    cls = {o["id"]: (o["class"], o["sim_part"]) for o in graph["objects"]}
    return {(f"{cls[r['subject']][0]}{cls[r['subject']][1]}", r["predicate"],
             f"{cls[r['object']][0]}{cls[r['object']][1]}") for r in graph["relations"]}


def test_sphere_behind_plate_is_occluded_by_it_not_the_reverse() -> None:
    sim = scene_from_canopy(hand_scene("leaf"), 320, 180)
    try:
        t = _triples(sim.graph)
    finally:
        sim.close()
    assert ("fruit3", "occluded", "leaf4") in t
    assert ("leaf4", "occluded", "fruit3") not in t
    assert ("leaf4", "in_front_of", "fruit3") in t
    assert ("fruit3", "in_front_of", "leaf4") not in t


def test_attachment_follows_the_plant_tree() -> None:
    sim = scene_from_canopy(hand_scene("leaf"), 320, 180)
    try:
        t = {x for x in _triples(sim.graph) if x[1] == "attached_to"}
    finally:
        sim.close()
    assert t == {("fruit3", "attached_to", "pedicel2"), ("pedicel2", "attached_to", "stem1"),
                 ("leaf4", "attached_to", "stem1")}


def test_objects_carry_core_fields_and_metric_geometry() -> None:
    sim = scene_from_canopy(hand_scene("none"), 320, 180)
    try:
        graph = sim.graph
    finally:
        sim.close()
    fruit = next(o for o in graph["objects"] if o["class"] == "fruit")
    assert fruit["attributes"] == ["red"] and fruit["score"] == 1.0
    x1, y1, x2, y2 = fruit["bbox"]
    assert 0 <= x1 < x2 <= 320 and 0 <= y1 < y2 <= 180
    # the fruit's front surface is 0.57 m from the camera along the optical axis
    assert abs(fruit["depth"] - 0.57) < 0.01
    assert fruit["visible_fraction"] > 0.9
    assert set(graph["camera"]) >= {"width", "height", "fx", "fy", "cx", "cy", "T_base_camera"}


def test_rigid_stem_in_front_is_an_occluder() -> None:
    sim = scene_from_canopy(hand_scene("stem"), 320, 180)
    try:
        t = _triples(sim.graph)
    finally:
        sim.close()
    assert ("fruit3", "occluded", "stem4") in t
    assert ("stem4", "in_front_of", "fruit3") in t
