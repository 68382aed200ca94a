"""perception.data.convert: ``agrilogic sgg import|export`` pick the reader and writer by format."""

from __future__ import annotations

import argparse
from pathlib import Path

from agrilogic.scene import Scene, scene_from_json
from perception.data.convert import export_scenes, import_scenes
from perception.data.synthetic import draw_canopy


def _drawn(n: int = 2) -> list[Scene]:
    out = []
    for seed in range(n):
        raw = draw_canopy(seed)[1]
        raw["image"] = f"{raw['scene_id']}.png"
        out.append(scene_from_json(raw))
    return out


def test_coco_export_then_import_gives_the_same_objects(tmp_path: Path) -> None:
    scenes = _drawn()
    written = export_scenes("coco", scenes, str(tmp_path / "inst.json"), str(tmp_path / "rels"))
    assert written.exists()
    args = argparse.Namespace(source="coco", input=str(tmp_path / "inst.json"), relationships=str(tmp_path / "rels"))
    back = import_scenes(args)
    assert [len(s.objects) for s in back] == [len(s.objects) for s in scenes]
    assert [sorted(o.cls for o in s.objects) for s in back] == [sorted(o.cls for o in s.objects) for s in scenes]
    assert [len(s.relations) for s in back] == [len(s.relations) for s in scenes]
