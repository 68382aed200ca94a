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


# -- hostile and empty inputs to the model commands (issue #31) ---------------------------------
def _blank(path, size, colour):
    from PIL import Image

    Image.new("RGB", size, colour).save(path)
    return path


@pytest.mark.parametrize(("size", "colour"), [((1, 1), (0, 0, 0)), ((64, 48), (255, 255, 255)),
                                              ((320, 180), (0, 0, 0))])
def test_predict_on_an_image_with_nothing_in_it_is_an_empty_scene(tmp_path, capsys, size, colour):
    pytest.importorskip("torch")
    image = _blank(tmp_path / "blank.png", size, colour)
    assert main(["sgg", "predict", str(image), "--threads", "1", "--out", str(tmp_path / "p.json")]) == 0
    scene = json.loads((tmp_path / "p.json").read_text())
    assert scene["objects"] == [] and scene["relations"] == []
    assert (scene["width"], scene["height"]) == size


def test_predict_refuses_an_image_too_large_from_its_header_in_one_line(tmp_path, capsys):
    pytest.importorskip("torch")
    from tests.perception.test_image_io import png_declaring

    (tmp_path / "bomb.png").write_bytes(png_declaring(20000, 20000))
    assert main(["sgg", "predict", str(tmp_path / "bomb.png"), "--threads", "1"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("agrilogic: error:") and "\n" not in err and "20000 x 20000" in err


def test_predict_checks_the_image_header_before_the_model_loads(tmp_path, capsys, monkeypatch):
    pytest.importorskip("torch")
    from perception.model import predict
    from tests.perception.test_image_io import png_declaring

    def no_model(*_args, **_kwargs):
        raise AssertionError("the model was loaded for an image that is refused from its header")

    monkeypatch.setattr(predict, "load_model", no_model)
    (tmp_path / "bomb.png").write_bytes(png_declaring(20000, 20000))
    assert main(["sgg", "predict", str(tmp_path / "bomb.png"), "--threads", "1"]) == 2
    assert "20000 x 20000" in capsys.readouterr().err
    assert main(["sgg", "predict", str(tmp_path / "missing.png"), "--threads", "1"]) == 2


def test_predict_names_a_bundle_image_by_the_bundle_scene_id_and_eval_matches_it(tmp_path, capsys):
    pytest.importorskip("torch")
    bundle = tmp_path / "b42"
    bundle.mkdir()
    _blank(bundle / "rgb.png", (96, 64), (0, 0, 0))
    gt = {"scene_id": "sim-42-ripe_free", "sim": {"seed": 42}, "image": "rgb.png",
          "objects": [{"id": 1, "class": "fruit", "bbox": [10, 10, 30, 30], "attributes": ["red"]}], "relations": []}
    (bundle / "scene.json").write_text(json.dumps(gt))
    preds = tmp_path / "preds"
    preds.mkdir()
    assert main(["sgg", "predict", str(bundle / "rgb.png"), "--threads", "1", "--out", str(preds / "p.json")]) == 0
    assert json.loads((preds / "p.json").read_text())["scene_id"] == "sim-42-ripe_free"
    gts = tmp_path / "gts"
    gts.mkdir()
    (gts / "scene.json").write_text(json.dumps(gt))
    capsys.readouterr()
    assert main(["sgg", "eval", "--pred-scenes", str(preds), "--gt-scenes", str(gts), "--mode", "sgdet"]) == 0
    assert main(["sgg", "predict", str(bundle / "rgb.png"), "--threads", "1", "--scene-id", "mine",
                 "--out", str(preds / "p.json")]) == 0
    assert json.loads((preds / "p.json").read_text())["scene_id"] == "mine"


def test_a_copied_model_folder_loads_only_once_sealed(tmp_path, capsys):
    pytest.importorskip("torch")
    import shutil

    from perception.shipped import DEFAULT_MODEL, SHIPPED_DIR

    copy = tmp_path / "copy"
    shutil.copytree(SHIPPED_DIR / DEFAULT_MODEL, copy)
    image = _blank(tmp_path / "x.png", (32, 32), (0, 0, 0))
    assert main(["sgg", "predict", str(image), "--checkpoint", str(copy), "--threads", "1"]) == 2
    assert "no digest.json" in capsys.readouterr().err
    assert main(["sgg", "seal", str(copy)]) == 0
    assert "sealed" in capsys.readouterr().out
    assert main(["sgg", "predict", str(image), "--checkpoint", str(copy), "--threads", "1", "--out",
                 str(tmp_path / "p.json")]) == 0
    assert main(["sgg", "seal", str(SHIPPED_DIR / DEFAULT_MODEL)]) == 2  # its digests are the code's
    (copy / "config.json").write_text("{}")
    assert main(["sgg", "seal", str(copy)]) == 2  # what would not load is not sealed
    assert not (copy / "digest.json").exists()


def test_train_name_cannot_leave_the_model_cache(tmp_path, capsys, monkeypatch):
    pytest.importorskip("torch")
    cache = tmp_path / "home" / "cache"
    monkeypatch.setenv("AGRILOGIC_CACHE", str(cache))
    monkeypatch.chdir(tmp_path)
    write_canopies(tmp_path / "data", range(1), SPEC)
    before = sorted(p for p in tmp_path.rglob("*"))
    for name in ("../..", "../x", "/tmp/evil", ".."):
        assert main(["sgg", "train", "--data", str(tmp_path / "data"), "--profile", "tiny", "--steps", "1",
                     "--name", name, "--quiet", "--device", "cpu"]) == 2
        err = capsys.readouterr().err.strip()
        assert "not a run name" in err and "\n" not in err
    assert sorted(p for p in tmp_path.rglob("*")) == before  # nothing written anywhere


def test_a_thread_count_past_the_cpus_is_one_line_not_a_crash(tmp_path, capsys):
    from PIL import Image

    from agrilogic.threads import max_threads

    Image.new("RGB", (8, 6)).save(tmp_path / "x.png")
    assert main(["sgg", "predict", str(tmp_path / "x.png"), "--threads", str(max_threads() + 1)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--threads: must be an integer in [1, " in err
