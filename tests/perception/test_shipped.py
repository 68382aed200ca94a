"""The shipped simulated-canopy model: its digest, its size, names, and what it sees in a new scene."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from agrilogic.errors import InputError
from perception import shipped
from perception.shipped import (
    CHECKPOINT,
    CONFIG,
    DEFAULT_MODEL,
    DIGEST,
    EVAL,
    SHIPPED_DIR,
    SHIPPED_SHA256,
    cache_dir,
    check_run_name,
    check_shipped,
    operating_tau_det,
    resolve_model,
)

SHIPPED = SHIPPED_DIR / DEFAULT_MODEL


def test_the_shipped_model_is_one_small_file_with_its_digest_config_and_evaluation() -> None:
    assert resolve_model(None) == resolve_model(DEFAULT_MODEL) == SHIPPED
    check_shipped(SHIPPED)  # raises when the sha256 differs
    assert (SHIPPED / CHECKPOINT).stat().st_size <= 25 * 1024 * 1024
    meta = json.loads((SHIPPED / CONFIG).read_text())
    assert meta["dtype"] == "int8 rows + float16"
    assert meta["train"]["model"]["detector"]["backbone"] == "efficientnet_lite0"
    assert meta["train"]["data"].startswith("runs/sim")  # the project's own simulated canopies only
    evaluation = json.loads((SHIPPED / EVAL).read_text())
    assert {"model", "frequency_baseline", "ceiling"} <= set(evaluation)
    assert sorted(p.name for p in SHIPPED.iterdir()) == [CHECKPOINT, CONFIG, EVAL]


def test_a_damaged_file_or_an_unknown_name_is_one_line(tmp_path: Path) -> None:
    copy = tmp_path / "m"
    shutil.copytree(SHIPPED, copy)
    with (copy / CHECKPOINT).open("r+b") as f:
        f.seek(1000)
        byte = f.read(1)
        f.seek(1000)
        f.write(bytes([byte[0] ^ 0xFF]))
    with pytest.raises(InputError, match="differs from the recorded"):
        check_shipped(copy, DEFAULT_MODEL)
    with pytest.raises(InputError, match=f"shipped: {DEFAULT_MODEL}") as exc:
        resolve_model("no-such-model-anywhere")
    assert "\n" not in exc.value.one_line()
    # named by path, the copy is checked too: it carries no digest.json, and a flipped byte never loads
    with pytest.raises(InputError, match="no digest.json") as exc:
        resolve_model(str(copy))
    assert "\n" not in exc.value.one_line()


def test_the_shipped_digests_live_in_the_code_and_cover_the_configuration_too(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    assert set(SHIPPED_SHA256[DEFAULT_MODEL]) == {CHECKPOINT, CONFIG}
    fake = tmp_path / "shipped"
    shutil.copytree(SHIPPED_DIR, fake)
    monkeypatch.setattr(shipped, "SHIPPED_DIR", fake)
    model = fake / DEFAULT_MODEL
    assert resolve_model(DEFAULT_MODEL) == model and resolve_model(str(model)) == model
    # replace the weights AND the digest in the folder's config.json: the code's digest still refuses it
    data = bytearray((model / CHECKPOINT).read_bytes())
    data[5000] ^= 0x10
    (model / CHECKPOINT).write_bytes(bytes(data))
    meta = json.loads((model / CONFIG).read_text())
    meta["sha256"] = hashlib.sha256(bytes(data)).hexdigest()
    (model / CONFIG).write_text(json.dumps(meta, indent=1) + "\n")
    (model / DIGEST).write_text(json.dumps({CHECKPOINT: meta["sha256"], CONFIG: "0" * 64}))
    for spec in (DEFAULT_MODEL, str(model), str(model / CHECKPOINT)):
        with pytest.raises(InputError, match="differs from the recorded"):
            resolve_model(spec)
    # the configuration alone changed (the weights as shipped): refused as well
    shutil.copyfile(SHIPPED / CHECKPOINT, model / CHECKPOINT)
    with pytest.raises(InputError, match="config.json: sha256"):
        resolve_model(DEFAULT_MODEL)


def test_a_run_name_stays_inside_the_model_cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("AGRILOGIC_CACHE", str(tmp_path / "cache"))
    assert cache_dir("laboro-fruit") == tmp_path / "cache" / "models" / "laboro-fruit"
    for bad in ("../..", "..", "a/b", "/etc", ".hidden", "-x", "a\x00b", "x" * 101, "a..b"):
        with pytest.raises(InputError, match="not a run name"):
            check_run_name(bad)
    with pytest.raises(InputError) as exc:
        resolve_model("../../nowhere")
    assert "\n" not in exc.value.one_line()


def test_the_shipped_model_names_its_operating_point_and_a_bad_one_is_one_line(tmp_path: Path) -> None:
    meta = json.loads((SHIPPED / CONFIG).read_text())
    point = meta["operating_point"]  # chosen on validation trials, never on the test trials (docs/perception.md)
    assert operating_tau_det(SHIPPED) == point["tau_det"] and 0.05 < point["tau_det"] < 1.0
    assert "seed 1" in point["chosen_on"]
    folder = tmp_path / "m"
    folder.mkdir()
    (folder / CONFIG).write_text(json.dumps({"train": {}}))
    assert operating_tau_det(folder) is None
    for bad in ("high", 1.5, -0.1, True):
        (folder / CONFIG).write_text(json.dumps({"train": {}, "operating_point": {"tau_det": bad}}))
        with pytest.raises(InputError, match="operating_point.tau_det") as exc:
            operating_tau_det(folder)
        assert "\n" not in exc.value.one_line()


def _iou(a: list[float], b: list[float]) -> float:
    ix = max(0.0, min(a[2], b[2]) - max(a[0], b[0]))
    iy = max(0.0, min(a[3], b[3]) - max(a[1], b[1]))
    inter = ix * iy
    return inter / ((a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter)


# seeds outside the training set (scripts/sim_dataset.py renders 900000-900239). The shipped model finds
# the fruits at least half visible (docs/perception.md, recall by visible fraction). Leaves are planted so
# that the approach alone has no access (asp/reference.lp), and at 320x180 a ripe_leaf_occluded target is
# then 0.1-0.55 visible (seeds 123004-123011) and 15 px wide: the model misses it (strict xfail: this case
# fails the day the hidden fruits are found, and then belongs in SCENES).
SCENES = [(123001, "ripe_free", 640, 360), (123002, "ripe_leaf_occluded", 640, 360),
          (123003, "ripe_stem_occluded", 640, 360), (123004, "ripe_free", 320, 180),
          pytest.param(123004, "ripe_leaf_occluded", 320, 180, marks=pytest.mark.xfail(
              strict=True, reason="a 0.31-visible target at 320x180: the hidden fruits are not found yet"))]


@pytest.mark.parametrize(("seed", "scenario", "width", "height"), SCENES)
def test_sgg_predict_finds_the_reference_target_in_a_new_scene(seed: int, scenario: str, width: int, height: int,
                                                               tmp_path: Path, capsys: pytest.CaptureFixture[str]
                                                               ) -> None:
    os.environ.setdefault("MUJOCO_GL", "egl")  # before MuJoCo is imported: headless rendering
    pytest.importorskip("torchvision")
    pytest.importorskip("efficientnet_lite_pytorch")
    pytest.importorskip("mujoco")
    from agrilogic.sim.bundle import generate_scene, write_bundle

    scene = generate_scene(seed, scenario, width, height)
    try:
        bundle = write_bundle(scene, tmp_path / "b")
    finally:
        scene.close()
    gt = json.loads((bundle / "gt.json").read_text())
    truth = {o["id"]: o for o in json.loads((bundle / "scene.json").read_text())["objects"]}
    target = truth[gt["target_id"]]
    # in its own process: torchvision must not be imported after a MuJoCo EGL render in this one
    run = subprocess.run([sys.executable, "-m", "agrilogic", "sgg", "predict", str(bundle / "rgb.png"), "--threads",
                          "1", "--out", str(tmp_path / "p.json")], capture_output=True, text=True, timeout=600,
                         check=False)
    assert run.returncode == 0, run.stderr[-2000:]
    predicted_scene = json.loads((tmp_path / "p.json").read_text())
    predicted = predicted_scene["objects"]
    tau = operating_tau_det(SHIPPED)  # no --tau-det: the model's own operating point
    assert predicted_scene["perception"]["gates"]["tau_det"] == tau
    assert predicted and min(o["score"] for o in predicted) >= tau
    hits = [o for o in predicted if o["class"] == "fruit" and _iou(o["bbox"], target["bbox"]) >= 0.5]
    assert hits, f"no predicted fruit on the reference target {target['bbox']}"
    assert set(target["attributes"]) <= set(hits[0]["attributes"])  # the colour: red
    # what hangs from what: every ordered pair of detections reaches the relation head, so the admitted
    # graph holds most of the ground truth's attached_to (a class-only cap on the pairs once admitted 2 of 119)
    match = {}
    for o in predicted:
        best = max(((_iou(o["bbox"], t["bbox"]), t["id"]) for t in truth.values() if t["class"] == o["class"]),
                   default=(0.0, -1))
        if best[0] >= 0.5:
            match[o["id"]] = best[1]
    found = {(match.get(r["subject"]), r["predicate"], match.get(r["object"]))
             for r in json.loads((tmp_path / "p.json").read_text())["relations"]}
    truth_relations = json.loads((bundle / "scene.json").read_text())["relations"]
    attached = [(r["subject"], r["predicate"], r["object"]) for r in truth_relations if r["predicate"] == "attached_to"]
    assert attached and sum(a in found for a in attached) >= len(attached) / 3, (len(attached), found)
