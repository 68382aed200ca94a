"""The Laboro Tomato export: class mapping, round trip, and the real-photo path on a few shared images.

The photos are CC BY-NC-SA and live outside the repository, in ``../shared/datasets/
laboro_tomato_big/`` beside the checkout; the tests that need them skip when it is absent.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from agrilogic.scene import scene_from_json
from perception.data.laboro import CLASS_MAP, default_root, read_laboro, write_laboro

ROOT = Path(__file__).resolve().parents[2]
LABORO = ROOT.parent / "shared" / "datasets" / "laboro_tomato_big"
needs_photos = pytest.mark.skipif(not (LABORO / "annotations" / "valid.json").is_file(),
                                  reason="shared Laboro Tomato photos not present")


def test_mapping_round_trip(tmp_path):
    assert CLASS_MAP["b_fully_ripened"] == ("fruit", "red")
    assert CLASS_MAP["b_half_ripened"] == ("fruit", "yellow")
    assert CLASS_MAP["b_green"] == ("fruit", "green")
    assert default_root() == LABORO
    raw = {"scene_id": "x", "image": "x.jpg", "width": 64, "height": 64,
           "objects": [{"id": 1, "class": "fruit", "bbox": [1, 2, 30, 40], "attributes": ["red"]},
                       {"id": 2, "class": "fruit", "bbox": [30, 2, 60, 40], "attributes": ["green"]}]}
    out = write_laboro([scene_from_json(raw)], tmp_path / "annotations" / "train.json")
    coco = json.loads(out.read_text())
    assert {c["name"] for c in coco["categories"]} == {"b_fully_ripened", "b_half_ripened", "b_green"}
    (back,) = read_laboro(tmp_path, "train")
    assert [o.attributes for o in back.objects] == [("red",), ("green",)]
    assert [o.bbox_px for o in back.objects] == [(1, 2, 30, 40), (30, 2, 60, 40)]
    assert back.extras["image"].endswith("train/x.jpg")


@needs_photos
def test_shared_photos_are_read():
    scenes = read_laboro(LABORO, "valid")
    assert len(scenes) == 67
    assert {a for s in scenes for o in s.objects for a in o.attributes} == {"red", "yellow", "green"}
    assert all(o.cls == "fruit" for s in scenes for o in s.objects) and not any(s.relations for s in scenes)
    assert Path(scenes[0].extras["image"]).is_file()


@needs_photos
def test_real_photo_path_trains_and_evaluates(tmp_path, capsys):
    """Detector + colour on three photos for two steps, then eval-coco on three others."""
    torch = pytest.importorskip("torch")
    torch.set_num_threads(1)
    from perception.cli import main

    data = tmp_path / "photos"
    data.mkdir()
    for scene in read_laboro(LABORO, "train")[:3]:  # scene JSONs pointing at the shared photos, not copies
        (data / f"{scene.scene_id}.json").write_text(json.dumps(scene.to_json()))
    run = tmp_path / "laboro-fruit-smoke"
    assert main(["sgg", "train", "--data", str(data), "--profile", "tiny", "--steps", "2", "--detector-only",
                 "--all-splits", "--out", str(run), "--quiet", "--device", "cpu"]) == 0
    meta = json.loads((run / "config.json").read_text())
    assert meta["train"]["model"]["relations"] is False
    capsys.readouterr()
    assert main(["sgg", "eval-coco", "--checkpoint", str(run), "--images", str(LABORO / "valid"),
                 "--annotations", str(LABORO / "annotations" / "valid.json"), "--limit", "3", "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["num_images"] == 3 and res["num_fruits"] > 0
    assert 0.0 <= res["mAP50"] == res["fruit_map50"] <= 1.0 and 0.0 <= res["colour_accuracy"] <= 1.0
