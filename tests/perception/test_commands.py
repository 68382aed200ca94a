"""``agrilogic sgg ...`` (perception.commands): import/export/perturb/eval without torch;
train/predict/eval/eval-coco with it."""

from __future__ import annotations

import json

import pytest

from agrilogic.scene import load_scene, scene_from_json
from perception.cli import main
from perception.data.laboro import write_laboro
from perception.data.synthetic import CanopySpec, write_canopies

SPEC = CanopySpec(width=128, height=96)


def test_export_import_perturb_and_score_scenes(tmp_path, capsys):
    write_canopies(tmp_path / "gt", range(3), SPEC)
    assert main(["sgg", "export", "coco", str(tmp_path / "gt"), "--out", str(tmp_path / "coco.json"),
                 "--relationships", str(tmp_path / "rels")]) == 0
    assert main(["sgg", "import", "coco", str(tmp_path / "coco.json"), "--relationships", str(tmp_path / "rels"),
                 "--out", str(tmp_path / "back")]) == 0
    back = load_scene(tmp_path / "back" / "drawn-000001.json")
    orig = load_scene(tmp_path / "gt" / "drawn-000001.json")
    assert len(back.relations) == len(orig.relations) and len(back.objects) == len(orig.objects)
    assert main(["sgg", "perturb", str(tmp_path / "gt"), "--out", str(tmp_path / "noisy"), "--preset", "mild"]) == 0
    capsys.readouterr()
    assert main(["sgg", "eval", "--pred-scenes", str(tmp_path / "noisy"), "--gt-scenes", str(tmp_path / "gt"),
                 "--mode", "sgdet", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert 0.0 < report["sgdet"]["relations"]["recall"]["50"] <= 1.0
    assert main(["sgg", "eval", "--pred-scenes", str(tmp_path / "gt"), "--gt-scenes", str(tmp_path / "gt"),
                 "--mode", "predcls", "--json"]) == 0
    perfect = json.loads(capsys.readouterr().out)["predcls"]
    # Ground truth scored against itself: without the graph constraint everything is found; with
    # it, pairs that carry two predicates (attached_to + in_front_of) can only score one of them.
    assert perfect["relations_no_graph_constraint"]["recall"]["50"] == 1.0
    assert perfect["relations"]["recall"]["50"] < 1.0
    assert main(["sgg", "eval", "--pred-scenes", str(tmp_path / "gt"), "--gt-scenes", str(tmp_path / "gt"),
                 "--mode", "predcls"]) == 0
    assert "| PredCls | scenes | GT | GT |" in capsys.readouterr().out


def test_vg_export_import(tmp_path):
    pytest.importorskip("h5py")
    write_canopies(tmp_path / "gt", range(2), SPEC)
    assert main(["sgg", "export", "vg", str(tmp_path / "gt"), "--out", str(tmp_path / "vg")]) == 0
    assert main(["sgg", "import", "vg", str(tmp_path / "vg"), "--out", str(tmp_path / "back")]) == 0
    assert len(list((tmp_path / "back").glob("*.json"))) == 2


def test_train_predict_plan_eval_and_eval_coco(tmp_path, capsys):
    torch = pytest.importorskip("torch")
    torch.set_num_threads(1)
    from agrilogic.cli import main as agrilogic_main

    write_canopies(tmp_path / "data", range(2), SPEC)
    run = tmp_path / "run"
    assert main(["sgg", "train", "--data", str(tmp_path / "data"), "--profile", "tiny", "--steps", "1",
                 "--min-size", "96", "--max-size", "128", "--all-splits", "--out", str(run), "--quiet",
                 "--device", "cpu"]) == 0
    assert "step 1/1" in capsys.readouterr().out
    image = tmp_path / "data" / "drawn-000000.png"
    scene_path = tmp_path / "scene.json"
    assert main(["sgg", "predict", str(image), "--checkpoint", str(run), "--out", str(scene_path),
                 "--k-rel", "10"]) == 0
    scene = scene_from_json(json.loads(scene_path.read_text()))
    assert len(scene.relations) <= 10
    assert agrilogic_main(["facts", str(scene_path)]) == 0
    assert agrilogic_main(["plan", str(scene_path)]) in (0, 1)  # a plan came out (valid or not), no error
    capsys.readouterr()
    assert main(["sgg", "eval", "--checkpoint", str(run), "--data", str(tmp_path / "data"), "--split", "all",
                 "--mode", "predcls,sgdet", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out["model"]) == {"predcls", "sgdet"} and set(out["frequency_baseline"]) == {"predcls", "sgdet"}
    fruit_only = []
    for p in sorted((tmp_path / "data").glob("*.json")):
        raw = json.loads(p.read_text())
        raw["objects"] = [o for o in raw["objects"] if o["class"] == "fruit"]
        raw["relations"] = []
        fruit_only.append(scene_from_json(raw))
    write_laboro(fruit_only, tmp_path / "fruit.json")
    assert main(["sgg", "eval-coco", "--checkpoint", str(run), "--images", str(tmp_path / "data"),
                 "--annotations", str(tmp_path / "fruit.json"), "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["num_images"] == 2 and 0.0 <= res["fruit_map50"] <= 1.0
