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


def _instances(annotations, placeholder=True):
    cats = [{"id": 1, "name": "fruit"}] + ([{"id": 2, "name": "Tomatos"}] if placeholder else [])
    return {"images": [{"id": 1, "width": 640, "height": 480, "file_name": "s.jpg"}], "categories": cats,
            "annotations": annotations}


def test_annotations_not_taken_as_objects_are_counted_with_their_reason(tmp_path):
    from perception.data.coco import drop_summary

    anns = [{"id": 1, "image_id": 1, "category_id": 1, "bbox": [0, 0, 10, 10]},
            {"id": 2, "image_id": 1, "category_id": 1, "bbox": [0, 0, 0, 10]},  # empty box
            {"id": 3, "image_id": 1, "category_id": 2, "bbox": [0, 0, 10, 10]},  # placeholder category
            {"id": 4, "image_id": 1, "category_id": 1, "bbox": [50, 50, 100, 100], "iscrowd": 1},
            {"id": 5, "image_id": 1, "category_id": 1, "bbox": [300, 50, 10, 10], "ignore": 1}]
    (tmp_path / "i.json").write_text(json.dumps(_instances(anns)))
    dropped: dict[str, int] = {}
    (scene,) = read_coco(tmp_path / "i.json", ignore_categories=("Tomatos",), dropped=dropped)
    assert [o.id for o in scene.objects] == [1]
    assert dropped == {"placeholder category": 1, "empty box": 1, "crowd or ignore region": 2}
    assert drop_summary(dropped) == ("4 annotation(s) not taken as objects: 1 placeholder category, 1 empty box, "
                                     "2 crowd or ignore region")
    regions = scene.extras["ignore_regions"]
    assert [r["crowd"] for r in regions] == [True, False] and regions[0]["bbox"] == [50.0, 50.0, 150.0, 150.0]
    assert drop_summary({"empty box": 0}) is None


def test_the_import_command_says_how_many_annotations_it_dropped(tmp_path, capsys):
    from perception.cli import main

    anns = [{"id": 1, "image_id": 1, "category_id": 1, "bbox": [0, 0, 10, 10]},
            {"id": 2, "image_id": 1, "category_id": 1, "bbox": [0, 0, 10, -1]}]
    (tmp_path / "i.json").write_text(json.dumps(_instances(anns, placeholder=False)))
    assert main(["sgg", "import", "coco", str(tmp_path / "i.json"), "--out", str(tmp_path / "o")]) == 0
    err = capsys.readouterr().err.strip()
    assert err == "agrilogic: note: 1 annotation(s) not taken as objects: 1 empty box"


@pytest.mark.parametrize("change", [
    {"annotations": {"bad": 1}}, {"annotations": [1, 2]}, {"images": "x"}, {"categories": [[1, "fruit"]]},
    {"ann": {"bbox": ["0", 0, 10, 10]}}, {"ann": {"bbox": [0, 0, 10]}}, {"ann": {"bbox": 5}},
    {"ann": {"bbox": [0, 0, float("inf"), 10]}}, {"ann": {"category_id": [1]}}, {"ann": {"image_id": {"a": 1}}},
    {"ann": {"iscrowd": "yes"}}, {"ann": {"ignore": 2}}, {"ann": {"segmentation": ["a", "b"], "bbox": None}},
    {"ann": {"id": [3]}}, {"image": {"id": [1]}},
])
def test_coco_values_of_the_wrong_type_are_one_line(tmp_path, change):
    from agrilogic.cli.exit_codes import run_command

    doc = _instances([{"id": 1, "image_id": 1, "category_id": 1, "bbox": [0, 0, 10, 10]}], placeholder=False)
    if "ann" in change:
        doc["annotations"][0].update(change["ann"])
    elif "image" in change:
        doc["images"][0].update(change["image"])
    else:
        doc.update(change)
    (tmp_path / "i.json").write_text(json.dumps(doc))
    with pytest.raises(InputError) as exc:
        read_coco(tmp_path / "i.json")
    assert "\n" not in exc.value.one_line()
    assert run_command(lambda: len(read_coco(tmp_path / "i.json"))) == 2
