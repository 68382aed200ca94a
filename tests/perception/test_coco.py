"""COCO instances + the annotation tool's per-image relationships: read, write, round trip."""

from __future__ import annotations

import json

import pytest

from agrilogic.errors import InputError
from agrilogic.scene import Scene, scene_from_json
from perception.data.coco import read_coco, write_coco
from perception.data.synthetic import draw_canopy


def canonical(scene: Scene) -> tuple:
    """A scene up to object renumbering: objects in order, relations by object position."""
    pos = {o.id: k for k, o in enumerate(scene.objects)}
    objs = tuple((o.cls, tuple(round(v, 2) for v in o.bbox_px), round(o.score, 4), o.attributes)
                 for o in scene.objects)
    rels = tuple(sorted((pos[r.subject], r.predicate, pos[r.object], round(r.score, 4)) for r in scene.relations))
    return objs, rels


def drawn(n: int = 3) -> list[Scene]:
    out = []
    for seed in range(n):
        raw = draw_canopy(seed)[1]
        raw["image"] = f"{raw['scene_id']}.png"
        out.append(scene_from_json(raw))
    return out


def test_coco_tool_layout_is_read(tmp_path):
    instances = {"images": [{"id": 1, "width": 640, "height": 480, "file_name": "sample_1.jpg"}],
                 "categories": [{"id": 1, "name": "fruit"}, {"id": 2, "name": "stem"}],
                 "annotations": [{"id": 11, "image_id": 1, "category_id": 1, "bbox": [100, 120, 90, 80],
                                  "attributes": {"color": "green"}},
                                 {"id": 12, "image_id": 1, "category_id": 2, "bbox": [180, 80, 30, 120]}]}
    (tmp_path / "inst.json").write_text(json.dumps(instances))
    rel_dir = tmp_path / "json"
    rel_dir.mkdir()
    (rel_dir / "sample_1.json").write_text(json.dumps({"relationships": [[11, 12, "attached to"],
                                                                           [12, 11, "occludes"]]}))
    (scene,) = read_coco(tmp_path / "inst.json", rel_dir)
    assert [(o.id, o.cls, o.bbox_px, o.attributes) for o in scene.objects] == [
        (11, "fruit", (100.0, 120.0, 190.0, 200.0), ("green",)), (12, "stem", (180.0, 80.0, 210.0, 200.0), ())]
    assert [(r.subject, r.predicate, r.object) for r in scene.relations] == [
        (11, "attached_to", 12), (11, "occluded", 12)]
    (rel_dir / "sample_1.json").write_text(json.dumps({"relationships": [[11, 99, "near"]]}))
    with pytest.raises(InputError, match="not an object of this image"):
        read_coco(tmp_path / "inst.json", rel_dir)


def test_coco_round_trip(tmp_path):
    scenes = drawn()
    write_coco(scenes, tmp_path / "instances.json", tmp_path / "rels")
    back = read_coco(tmp_path / "instances.json", tmp_path / "rels")
    assert [canonical(s) for s in back] == [canonical(s) for s in scenes]
    assert json.loads((tmp_path / "rels" / "drawn-000000.json").read_text())["relationships"][0][2] in {
        "attached to", "occluded", "near", "in front of"}
