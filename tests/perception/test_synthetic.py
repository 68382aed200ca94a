"""Drawn canopies: seeded, valid core scenes, relations with the project's directions."""

from __future__ import annotations

import json

import numpy as np

from agrilogic.scene import load_scene, scene_from_json
from perception.data.synthetic import CanopySpec, draw_canopy, write_canopies


def test_seeded_and_valid(tmp_path):
    img_a, a = draw_canopy(4)
    img_b, b = draw_canopy(4)
    assert a == b and np.array_equal(np.asarray(img_a), np.asarray(img_b))
    assert img_a.size == (160, 120)
    scene = scene_from_json(a)
    assert {o.cls for o in scene.objects} <= {"fruit", "leaf", "stem", "pedicel"}
    paths = write_canopies(tmp_path, [4], CanopySpec(width=64, height=48))
    loaded = load_scene(paths[0])
    assert (tmp_path / str(loaded.extras["image"])).exists()
    assert json.loads(paths[0].read_text())["width"] == 64


def test_relation_directions():
    for seed in range(10):
        scene = scene_from_json(draw_canopy(seed)[1])
        cls = {o.id: o.cls for o in scene.objects}
        for r in scene.relations:
            if r.predicate == "attached_to":
                assert (cls[r.subject], cls[r.object]) in {("fruit", "pedicel"), ("pedicel", "stem"), ("leaf", "stem")}
            if r.predicate == "occluded":  # leaves are painted last: they are occluders, never occluded by a stem
                assert not (cls[r.subject] == "leaf" and cls[r.object] == "stem")
            if r.predicate == "near":
                assert any((x.subject, x.predicate, x.object) == (r.object, "near", r.subject) for x in scene.relations)
